#!/usr/bin/python3
"""validate-json.py SCHEMA FILE...: validate each JSON FILE against SCHEMA.

Prints one line per invalid file, "FILE: $.json.path: what is wrong", and
exits 0 when every file is valid, 1 when any is not, 2 on bad usage or a bad
schema.  "$ref"s between schemas resolve against every *.schema.json in the
schema's own folder (by their "$id"), never over the network.

Stricter than Python's json module, to agree with the solver's reader (cJSON):
NaN, Infinity and numbers too large for a double (1e400) are errors, and so is
a key given twice in one object.

Runs with Debian's /usr/bin/python3 and its python3-jsonschema (4.10).
"""
import glob
import json
import math
import os
import sys

try:
    import jsonschema
except ImportError:
    sys.stderr.write("validate-json.py: /usr/bin/python3 lacks jsonschema "
                     "(apt-get install python3-jsonschema)\n")
    sys.exit(2)


class BadJSON(ValueError):
    pass


def _reject_constant(name):
    raise BadJSON("%s is not a JSON number" % name)


def _finite_float(text):
    x = float(text)
    if math.isinf(x):
        raise BadJSON("number %s is too large for a double" % text)
    return x


def _finite_int(text):
    x = int(text)
    if abs(x) > sys.float_info.max:
        raise BadJSON("number %s... is too large for a double" % text[:20])
    return x


def _no_duplicates(pairs):
    obj = {}
    for key, value in pairs:
        if key in obj:
            raise BadJSON("duplicate key %s" % json.dumps(key))
        obj[key] = value
    return obj


def load_json(path):
    with open(path, encoding="utf-8") as f:
        return json.load(f, parse_constant=_reject_constant, parse_float=_finite_float,
                         parse_int=_finite_int, object_pairs_hook=_no_duplicates)


def json_path(parts):
    out = "$"
    for p in parts:
        if isinstance(p, int):
            out += "[%d]" % p
        elif p.isidentifier():
            out += "." + p
        else:
            out += "[%s]" % json.dumps(p)
    return out


def one_line(text):
    return " ".join(str(text).split())


def make_validator(schema_path):
    schema = load_json(schema_path)
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    store = {}
    folder = os.path.dirname(os.path.abspath(schema_path))
    for other in glob.glob(os.path.join(folder, "*.schema.json")):
        doc = load_json(other)
        if isinstance(doc, dict) and "$id" in doc:
            store[doc["$id"]] = doc
    resolver = jsonschema.RefResolver.from_schema(schema, store=store)
    return cls(schema, resolver=resolver)


def describe(error):
    """The deepest, most specific error of a failed validation, as one line."""
    best = jsonschema.exceptions.best_match([error])
    while best.context:
        best = jsonschema.exceptions.best_match(best.context)
    where = json_path(best.absolute_path)
    if best.validator is None:  # a false schema: a key this context forbids
        return "%s: not allowed here (see the description of the enclosing object)" % where
    if best.validator == "not" and isinstance(best.validator_value, dict) \
            and list(best.validator_value) == ["required"]:
        return "%s: must not have all of %s" % (where, ", ".join(best.validator_value["required"]))
    return "%s: %s" % (where, one_line(best.message))


def main(argv):
    if len(argv) < 3:
        sys.stderr.write("usage: validate-json.py SCHEMA FILE...\n")
        return 2
    try:
        validator = make_validator(argv[1])
    except (OSError, ValueError, jsonschema.exceptions.SchemaError) as e:
        sys.stderr.write("%s: bad schema: %s\n" % (argv[1], one_line(e)))
        return 2
    invalid = 0
    for path in argv[2:]:
        try:
            doc = load_json(path)
        except OSError as e:
            print("%s: cannot read: %s" % (path, one_line(e.strerror or e)))
            invalid += 1
            continue
        except ValueError as e:  # json.JSONDecodeError, BadJSON, UnicodeDecodeError
            print("%s: not valid JSON: %s" % (path, one_line(e)))
            invalid += 1
            continue
        try:
            error = jsonschema.exceptions.best_match(validator.iter_errors(doc))
        except jsonschema.exceptions.RefResolutionError as e:
            print("%s: unresolvable $ref: %s" % (path, one_line(e)))
            invalid += 1
            continue
        if error is not None:
            print("%s: %s" % (path, describe(error)))
            invalid += 1
    return 1 if invalid else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
