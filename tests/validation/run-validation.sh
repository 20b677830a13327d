#!/usr/bin/env bash
# make validate: granpack-solve against lmp, statistically (tests/validation/compare.py).
# Needs lmp driven from Python: apt-get install python3-lammps liblammps-dev.
# Packings are cached in build/validation/, so a rerun only does what is missing;
# arguments go to compare.py (--points, --seeds, --jobs, --work).
set -euo pipefail
cd "$(dirname "$0")/../.."
if ! /usr/bin/python3 -c 'import lammps; lammps.lammps(cmdargs=["-log", "none", "-screen", "none"]).close()' 2>/dev/null; then
  echo "validate: LAMMPS's Python module is missing: apt-get install python3-lammps liblammps-dev" >&2
  exit 2
fi
exec /usr/bin/python3 tests/validation/compare.py "$@"
