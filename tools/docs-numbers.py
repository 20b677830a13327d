#!/usr/bin/env python3
"""make docs-numbers: are the numbers the docs quote from runs still what
today's build gives?

The README and docs/*.md mark each quoted number with an HTML comment (not
shown on a rendered page) just before it:

  <!-- numbers: check NAME -->
      the text that follows (up to the next blank line, or the fenced block
      that follows) quotes a cheap run, which this script runs again with the
      build in BUILD (default build/) and compares, at the precision quoted:
        demo-table  a ``` block: `granpack table` of campaigns/demo.json
        fig4-kww    "phi_inf X ± E, alpha X ± E, beta X ± E" of
                    campaigns/fig4-cycles-small.json (report's fit_kww.csv)
        fig4-phi    "X (cycle K)": that campaign's mean phi after cycle K
        method-v    a ```json job block, then "PHI at P = P" per state and
                    "unjammed at PHI": granpack-solve on that job
  <!-- numbers: measured revision=REV command="..." -->
      a number of an expensive run (benchmarks, validation): listed with its
      revision and command, not run; REV must be a commit of this repository
      (where this is a git checkout).

Exits 1 naming each stale number (file:line, what is quoted, what the run
gives now), 0 when all agree.  Needs only Python's standard library.

  tools/docs-numbers.py [BUILD]
"""
import csv
import glob
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NUM = r"[0-9]+(?:\.[0-9]+)?"  # a plain quoted number, without a sentence's full stop
MARK = re.compile(r"<!--\s*numbers:\s*(check|measured)\s+(.*?)\s*-->")


class Marker:
    def __init__(self, path, line, kind, arg, lines):
        self.path, self.line, self.kind, self.arg = path, line, kind, arg
        self.lines = lines  # the file's lines, 0-based; the marker is at self.line - 1

    def where(self, offset=0):
        return "%s:%d" % (os.path.relpath(self.path, ROOT), self.line + offset)

    def paragraph(self, start=None):
        """[(line number, text)] of the lines after the marker (or from index
        `start`) up to a blank line or the next marker."""
        out, i = [], self.line if start is None else start
        while i < len(self.lines) and self.lines[i].strip() and not MARK.search(self.lines[i]):
            out.append((i + 1, self.lines[i]))
            i += 1
        return out

    def fenced(self, start=None):
        """(first line number, [lines]) of the first ``` block after the marker
        (or after line `start`), and the index of the line after it."""
        i = self.line if start is None else start
        while i < len(self.lines) and not self.lines[i].startswith("```"):
            i += 1
        if i == len(self.lines):
            return None, [], i
        j = i + 1
        while j < len(self.lines) and not self.lines[j].startswith("```"):
            j += 1
        return i + 2, self.lines[i + 1:j], j + 1


def markers():
    files = [os.path.join(ROOT, "README.md")] + sorted(glob.glob(os.path.join(ROOT, "docs", "*.md")))
    for path in files:
        with open(path, encoding="utf-8") as f:
            lines = f.read().split("\n")
        for n, text in enumerate(lines, 1):
            for m in MARK.finditer(text):
                yield Marker(path, n, m.group(1), m.group(2), lines)


def run(argv, **kw):
    p = subprocess.run(argv, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                       universal_newlines=True, **kw)
    return p.returncode, p.stdout


def must(argv):
    rc, out = run(argv)
    if rc != 0:
        sys.exit("docs-numbers: %s exited %d:\n%s" % (" ".join(argv), rc, out[-2000:]))
    return out


def decimals(quoted):
    """Digits after the point of a quoted plain number ("0.6538" -> 4)."""
    return len(quoted.split(".")[1]) if "." in quoted else 0


def same_plain(quoted, value):
    """Does value, rounded as quoted, read as quoted?"""
    return "%.*f" % (decimals(quoted), value) == "%.*f" % (decimals(quoted), float(quoted))


def same_sci(quoted, value):
    """The same for a number quoted as 4.7e-3 (its significant digits)."""
    mant = quoted.lower().split("e")[0]
    digits = max(len(mant.replace(".", "").lstrip("0")), 1)
    return "%.*e" % (digits - 1, value) == "%.*e" % (digits - 1, float(quoted))


class Runs:
    """The cheap runs, each made once, on demand, in a scratch directory."""

    def __init__(self, build, tmp):
        self.gp = os.path.join(build, "granpack")
        self.solve = os.path.join(build, "granpack-solve")
        self.tmp = tmp
        self.cache = {}

    def campaign(self, name):
        db = os.path.join(self.tmp, name + ".db")
        must([self.gp, "--db", db, "submit", "campaigns/%s.json" % name])
        print("docs-numbers: running campaigns/%s.json ..." % name, flush=True)
        must([self.gp, "--db", db, "run"])
        return db

    def demo_table(self):
        if "demo" not in self.cache:
            db = self.campaign("demo")
            self.cache["demo"] = must([self.gp, "--db", db, "table"])
        return self.cache["demo"]

    def fig4(self):
        if "fig4" not in self.cache:
            db = self.campaign("fig4-cycles-small")
            out = os.path.join(self.tmp, "fig4")
            # Without gnuplot report draws nothing and exits 1, but writes the CSVs.
            run([self.gp, "--db", db, "report", "--campaign", "fig4-cycles-small", "--paper-only", "-o", out])
            fits = os.path.join(out, "fit_kww.csv")
            if not os.path.exists(fits):
                sys.exit("docs-numbers: granpack report wrote no %s" % fits)
            with open(fits) as f:
                kww = list(csv.DictReader(f))
            phi = {}
            for row in csv.DictReader(must([self.gp, "--db", db, "export", "--campaign",
                                            "fig4-cycles-small"]).splitlines()):
                if row["state"].startswith("cycle "):
                    phi[int(row["state"].split()[1])] = float(row["phi_mean"])
            if len(kww) != 1 or kww[0]["status"] != "fitted":
                sys.exit("docs-numbers: fig4-cycles-small: expected one fitted KWW row, got %s" % kww)
            self.cache["fig4"] = (kww[0], phi)
        return self.cache["fig4"]

    def solve_job(self, text):
        job = os.path.join(self.tmp, "job-%d.json" % len(self.cache))
        res = job.replace(".json", ".result.json")
        with open(job, "w") as f:
            f.write(text)
        rc, out = run([self.solve, job, "-o", res])
        if rc != 0:
            sys.exit("docs-numbers: granpack-solve %s exited %d:\n%s" % (job, rc, out[-2000:]))
        with open(res) as f:
            return json.load(f)


def tokens(line):
    return line.split()


def check(m, runs, stale):
    """Compares one `check` marker's quoted numbers; returns how many it compared."""
    name = m.arg.split()[0] if m.arg else ""
    n = 0

    def differ(where, quoted, now, what):
        stale.append("%s: %s quotes %s, today's run gives %s" % (where, what, quoted, now))

    if name == "demo-table":
        first, quoted, _ = m.fenced()
        now = [l for l in runs.demo_table().split("\n") if l.strip()]
        quoted = [l for l in quoted if l.strip()]
        if not quoted:
            stale.append("%s: demo-table: no ``` block after the marker" % m.where())
        for k in range(max(len(quoted), len(now))):
            q = tokens(quoted[k]) if k < len(quoted) else []
            t = tokens(now[k]) if k < len(now) else []
            n += len(q)
            if q != t:
                j = next((i for i in range(max(len(q), len(t))) if (q[i:i + 1] or [None]) != (t[i:i + 1] or [None])), 0)
                differ(m.where(first + k - m.line), (q[j:j + 1] or ["(nothing)"])[0],
                       (t[j:j + 1] or ["(nothing)"])[0], "the demo's table (granpack table)")
                break
    elif name == "fig4-kww":
        kww, _ = runs.fig4()
        for ln, text in m.paragraph():
            where = m.where(ln - m.line)
            for p, v, e in re.findall(r"\b(phi_inf|phi_0|alpha|beta) (%s) ± (%s)" % (NUM, NUM), text):
                n += 2
                if not same_plain(v, float(kww[p])):
                    differ(where, v, "%.*f" % (decimals(v), float(kww[p])), "fig4-cycles-small's KWW " + p)
                if not same_plain(e, float(kww[p + "_err"])):
                    differ(where, "± " + e, "± %.*f" % (decimals(e), float(kww[p + "_err"])),
                           "fig4-cycles-small's KWW " + p + " error")
        if n == 0:
            stale.append("%s: fig4-kww: no \"phi_inf X ± E\" after the marker" % m.where())
    elif name == "fig4-phi":
        _, phi = runs.fig4()
        for ln, text in m.paragraph():
            for v, k in re.findall(r"([0-9]\.[0-9]+) \(cycle ([0-9]+)\)", text):
                n += 1
                now = phi.get(int(k))
                if now is None or not same_plain(v, now):
                    differ(m.where(ln - m.line), v, "none" if now is None else "%.*f" % (decimals(v), now),
                           "fig4-cycles-small's mean phi after cycle " + k)
        if n == 0:
            stale.append("%s: fig4-phi: no \"X (cycle K)\" after the marker" % m.where())
    elif name == "method-v":
        _, job, after = m.fenced()
        if not job:
            stale.append("%s: method-v: no ```json job block after the marker" % m.where())
            return 0
        while after < len(m.lines) and not m.lines[after].strip():
            after += 1
        para = m.paragraph(after)  # the sentence after the job block
        where = m.where(para[0][0] - m.line) if para else m.where()
        text = " ".join(t for _, t in para)
        r = runs.solve_job("\n".join(job) + "\n")
        states = r["states"]
        pairs = re.findall(r"([0-9]\.[0-9]+) at P = ([0-9.]+e-?[0-9]+)", text)
        for k, (v, p) in enumerate(pairs):
            n += 2
            if k >= len(states):
                differ(where, v, "no state %d" % k, "the method V job's phi")
                continue
            if not same_plain(v, states[k]["phi"]):
                differ(where, v, "%.*f" % (decimals(v), states[k]["phi"]), "the method V job's phi of state %d" % k)
            if not same_sci(p, states[k]["pressure_measured"]):
                differ(where, p, "%.3g" % states[k]["pressure_measured"],
                       "the method V job's measured pressure of state %d" % k)
        if len(pairs) != len(states):
            differ(where, "%d states" % len(pairs), "%d" % len(states), "the method V job's")
        u = re.search(r"unjammed at ([0-9]\.[0-9]+)", text)
        end = re.search(r"phi ([0-9]\.[0-9]+)", r.get("protocol_end") or "")
        if u:
            n += 1
            if not end or not same_plain(u.group(1), float(end.group(1))):
                differ(where, u.group(1), end.group(1) if end else r.get("protocol_end"),
                       "the method V job's unjamming phi")
        if n == 0:
            stale.append("%s: method-v: no \"PHI at P = P\" after the job" % where)
    else:
        stale.append("%s: unknown check %r (known: demo-table, fig4-kww, fig4-phi, method-v)" % (m.where(), name))
    return n


def main():
    build = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "build"))
    for prog in ("granpack", "granpack-solve"):
        if not os.access(os.path.join(build, prog), os.X_OK):
            sys.exit("docs-numbers: no %s in %s: run make first" % (prog, build))
    rev = must([os.path.join(build, "granpack"), "--version"]).split("revision:")[-1].strip()
    print("docs-numbers: today's build: revision %s" % rev)
    git = run(["git", "rev-parse", "--git-dir"])[0] == 0

    all_markers = list(markers())
    stale, measured, checked = [], [], 0
    tmp = tempfile.mkdtemp(prefix="gp-docs-numbers-")
    try:
        runs = Runs(build, tmp)
        for m in all_markers:
            if m.kind == "check":
                checked += check(m, runs, stale)
            else:
                rv = re.search(r"revision=(\S+)", m.arg)
                cmd = re.search(r'command="([^"]*)"', m.arg)
                if not rv or not cmd:
                    stale.append('%s: a measured marker needs revision=REV command="..."' % m.where())
                    continue
                if git and run(["git", "rev-parse", "--verify", "-q", rv.group(1) + "^{commit}"])[0] != 0:
                    stale.append("%s: revision %s is no commit of this repository" % (m.where(), rv.group(1)))
                measured.append("  %-24s revision %-8s %s" % (m.where(), rv.group(1), cmd.group(1)))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    print("docs-numbers: not re-run (expensive), each measured at its revision by its command:")
    print("\n".join(measured) if measured else "  (none)")
    if checked == 0 and not stale:
        stale.append("no `<!-- numbers: check ... -->` marker found in README.md or docs/*.md")
    if stale:
        print("docs-numbers: STALE (update the docs, and the revision they name, to today's run):")
        print("\n".join("  " + s for s in stale))
        return 1
    print("docs-numbers: %d quoted numbers re-run at revision %s, all as quoted" % (checked, rev))
    return 0


if __name__ == "__main__":
    sys.exit(main())
