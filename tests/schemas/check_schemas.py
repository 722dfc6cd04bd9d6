#!/usr/bin/env python3
"""Checks the JSON Schemas of demcal's input formats (docs/schemas/*.schema.json).

Usage: python3 tests/schemas/check_schemas.py <repo-root>

1. Every schema is a valid draft 2020-12 schema, named <format>.schema.json after the format it
   describes, and every "$ref" in it resolves. Definitions that several schemas use are written once,
   in common.schema.json (not a format), and referred to relatively ("common.schema.json#/$defs/x",
   against each schema's "$id"); refs are resolved locally from the schema files, never fetched.
2. Every format has a schema: the formats the C++ sources define (`*_schema = "demcal.X/N"`) and
   the formats of the bundled files.
3. Every bundled file whose top-level "schema" names a demcal format (walking data/, experiments/,
   docs/ and tests/ for *.json, skipping build/ and .git) validates against its format's schema; so
   do parameter sets embedded in other files (summary.json) and the JSON blocks of the Markdown
   files that name a format (// comments stripped).
4. Broken copies of valid examples (NEGATIVES below: an unknown key, a required key removed, a
   number out of the parser's range, a wrong type, ...) are all rejected.

Prints one line per format and exits non-zero on any failure, naming the file and the JSON path.
Needs the `jsonschema` package (4.10 or newer; Debian: python3-jsonschema).
"""
import copy
import json
import os
import re
import sys
import warnings
from urllib.parse import urljoin

try:
    from jsonschema import Draft202012Validator
    from jsonschema.exceptions import SchemaError

    # RefResolver (with a store of the local schemas) is what both Debian's 4.10 and current 4.x
    # support; 4.18+ deprecate it in favour of the `referencing` package, which 4.10 lacks. Silence
    # exactly that deprecation, nothing else.
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=DeprecationWarning, message=r"jsonschema\.RefResolver is deprecated")
        warnings.filterwarnings("ignore", category=DeprecationWarning,
                                message=r"jsonschema\.exceptions\.RefResolutionError is deprecated")
        from jsonschema import RefResolver
        from jsonschema.exceptions import RefResolutionError
except ImportError:
    print("check_schemas: the Python package 'jsonschema' is missing (Debian: apt-get install python3-jsonschema; "
          "scripts/setup.sh installs it)")
    sys.exit(1)

SCHEMA_DIR = os.path.join("docs", "schemas")
EXAMPLE_DIRS = ["data", "experiments", "docs", "tests"]
SKIP_DIRS = {"build", ".git"}
FORMAT_RE = re.compile(r"^demcal\.[a-z0-9-]+/[0-9]+$")
SOURCE_FORMAT_RE = re.compile(r"\w+_schema\s*=\s*\"(demcal\.[a-z0-9-]+/[0-9]+)\"")
COMMON_SCHEMA = "common.schema.json"  # the definitions several schemas share; not a format
COMMON_KEYS = {"$schema", "$id", "title", "description", "$comment", "$defs"}  # it validates no document itself

# ---------------------------------------------------------------------------------- negative cases
#
# Each case: (example it mutates, what it breaks, operation). An example is a file relative to the
# repository root; for a Markdown file, its first JSON block of the format. Operations take JSON
# pointers: ("set", "/a/0/b", value) replaces an existing value, ("add", "/a", "key", value) adds a
# key the object lacks, ("del", "/a/b") removes an existing key. A case whose target no longer exists
# in its example is a failure, so that the list cannot rot silently.

DOLLAR_SCHEMA = "https://demcal.invalid/schemas/x.schema.json"

NEGATIVES = {
    "demcal.campaign/1": [
        ("data/campaigns/identity.json", "unknown key \"$schema\" (the parser rejects it)", ("add", "", "$schema", DOLLAR_SCHEMA)),
        ("data/campaigns/identity.json", "required key fixed removed", ("del", "/fixed")),
        ("data/campaigns/identity.json", "required key schema removed", ("del", "/schema")),
        ("data/campaigns/identity.json", "seed of the wrong type", ("set", "/seed", "7")),
        ("experiments/paper/config.json", "scaling_factor above 100", ("set", "/scaling_factor", 101)),
        ("experiments/paper/config.json", "jobs below 1", ("set", "/jobs", 0)),
        ("experiments/paper/config.json", "unknown profile", ("set", "/profile", "slow")),
        ("data/campaigns/identity.json", "a sweep of 3 values", ("set", "/single_factor/0/values", [0.1, 0.15, 0.2])),
        ("data/campaigns/identity.json", "unknown measured unit", ("set", "/single_factor/0/measured/unit", "furlong")),
        ("data/campaigns/identity.json", "required measured removed", ("del", "/single_factor/0/measured")),
        ("experiments/paper/config.json", "parameter without a scope", ("set", "/single_factor/0/parameter", "restitution")),
        ("data/campaigns/identity.json", "screening alpha above 0.5", ("add", "/screening", "alpha", 0.6)),
        ("data/campaigns/identity.json", "unknown screening key", ("add", "/screening", "replicate_count", 3)),
        ("data/campaigns/identity.json", "screening power above 0.999", ("add", "/screening", "power", 1.0)),
        ("data/campaigns/identity.json", "not a Plackett-Burman run count", ("set", "/screening/runs", 10)),
        ("data/campaigns/identity.json", "box_behnken half_width below 0.01", ("set", "/box_behnken/half_width", 0)),
        ("data/campaigns/identity.json", "steepest_ascent steps above 50", ("set", "/steepest_ascent/steps", 51)),
        ("data/campaigns/identity.json", "verification replicates below 1", ("set", "/verification/replicates", 0)),
        ("data/campaigns/identity.json", "negative identity noise_sd", ("set", "/identity_tests/rebound/noise_sd", -0.1)),
        ("data/campaigns/identity.json", "unknown identity-test key", ("add", "/identity_tests/rebound", "slope", 1)),
        ("experiments/paper/config.json", "rebound drop_height above 2 m", ("add", "/tests/rebound", "drop_height", 3.0)),
        ("experiments/paper/config.json", "incline max_angle_deg above 89", ("add", "/tests/incline", "max_angle_deg", 90)),
        ("experiments/paper/config.json", "unknown plate", ("add", "/tests/rolling", "plate", "carpet")),
        ("experiments/paper/config.json", "negative repose powder_mass", ("set", "/tests/repose/quick/powder_mass", -0.001)),
        ("experiments/paper/config.json", "unknown repose key", ("add", "/tests/repose", "pour_rate", 1)),
        ("experiments/paper/config.json", "repose threads of the wrong type", ("set", "/tests/repose/threads", "1")),
        ("experiments/paper/config.json", "unknown test", ("add", "/tests", "sieve", {})),
        ("experiments/paper/config.json", "negative density", ("set", "/fixed/seed.density", -5)),
        ("experiments/paper/config.json", "unknown quantity", ("add", "/fixed", "seed.colour", 3)),
        ("experiments/paper/config.json", "poisson_ratio 0.5 (the range is open)", ("set", "/fixed/seed.poisson_ratio", 0.5)),
        ("experiments/paper/config.json", "reference value not a string",
         ("set", "/reference/seed-powder.restitution", 0.246)),
        ("data/campaigns/joint_identity.json", "box_behnken with 2 factors",
         ("set", "/joint/factors", [{"name": "powder-powder.static_friction", "low": 0.3, "high": 0.7},
                                    {"name": "powder-powder.rolling_friction", "low": 0.05, "high": 0.25}])),
        ("data/campaigns/joint_identity.json", "unknown joint design", ("set", "/joint/design", "taguchi")),
        ("data/campaigns/joint_identity.json", "joint center_points above 20", ("set", "/joint/center_points", 21)),
    ],
    "demcal.loop/1": [
        ("experiments/closing-the-loop/config.json", "unknown key \"$schema\"", ("add", "", "$schema", DOLLAR_SCHEMA)),
        ("experiments/closing-the-loop/config.json", "required key calibrate removed", ("del", "/calibrate")),
        ("experiments/closing-the-loop/config.json", "required key schema removed", ("del", "/schema")),
        ("experiments/closing-the-loop/config.json", "empty calibrate", ("set", "/calibrate", [])),
        ("experiments/closing-the-loop/config.json", "alpha above 0.5", ("add", "", "alpha", 0.9)),
        ("experiments/closing-the-loop/config.json", "jobs of the wrong type", ("set", "/jobs", "2")),
        ("experiments/closing-the-loop/config.json", "max_effects above 10", ("add", "", "max_effects", 11)),
        ("experiments/closing-the-loop/config.json", "unknown effect", ("add", "", "candidates", ["magic_dust"])),
        ("experiments/closing-the-loop/config.json", "unknown profile", ("set", "/profile", "fast")),
        ("experiments/closing-the-loop/config.json", "unknown rebound body", ("set", "/tests/rebound/body", "cube")),
        ("experiments/closing-the-loop/config.json", "poisson_ratio 0.5 (open range)", ("set", "/fixed/seed.poisson_ratio", 0.5)),
        ("experiments/closing-the-loop/config.json", "unknown calibrate key", ("add", "/calibrate/0", "step", 0.1)),
        ("experiments/closing-the-loop/config.json", "calibrate high removed", ("del", "/calibrate/0/high")),
        ("experiments/closing-the-loop/config-incline.json", "incline settle_time above 10 s",
         ("set", "/tests/incline/settle_time", 11)),
    ],
    "demcal.truth/1": [
        ("experiments/closing-the-loop/truth-drag.json", "unknown key \"$schema\"", ("add", "", "$schema", DOLLAR_SCHEMA)),
        ("experiments/closing-the-loop/truth-drag.json", "required key parameters removed", ("del", "/parameters")),
        ("experiments/closing-the-loop/truth-drag.json", "required key conditions removed", ("del", "/conditions")),
        ("experiments/closing-the-loop/truth-drag.json", "noise removed (no uncertainty)", ("del", "/noise")),
        ("experiments/closing-the-loop/truth-drag.json", "relative noise above 1", ("set", "/noise/relative", 1.5)),
        ("experiments/closing-the-loop/truth-drag.json", "zero noise", ("set", "/noise/relative", 0)),
        ("experiments/closing-the-loop/truth-drag.json", "replicates below 1", ("set", "/conditions/0/replicates", 0)),
        ("experiments/closing-the-loop/truth-drag.json", "unknown test", ("set", "/conditions/0/test", "sieve")),
        ("experiments/closing-the-loop/truth-drag.json", "unknown unit", ("set", "/units/rebound_height", "furlong")),
        ("experiments/closing-the-loop/truth-drag.json", "drag_factor above 100", ("set", "/parameters/air.drag_factor", 150)),
        ("experiments/closing-the-loop/truth-drag.json", "empty grid", ("set", "/conditions/0/grid/drop_height", [])),
        ("experiments/closing-the-loop/truth-drag.json", "unknown condition key", ("add", "/conditions/0", "seed", 3)),
        ("experiments/closing-the-loop/truth-drag.json", "seed of the wrong type", ("set", "/seed", "1")),
        ("experiments/closing-the-loop/truth-moisture.json", "incline tilt rate below 0.01 deg/s",
         ("set", "/tests/incline/tilt_rate_quick_deg_per_s", 0)),
    ],
    "demcal.scene/1": [
        ("data/scenes/drop.json", "unknown key \"$schema\"", ("add", "", "$schema", DOLLAR_SCHEMA)),
        ("data/scenes/drop.json", "required key time_step removed", ("del", "/time_step")),
        ("data/scenes/drop.json", "required key duration removed", ("del", "/duration")),
        ("data/scenes/drop.json", "poisson_ratio 0.7", ("set", "/materials/0/poisson_ratio", 0.7)),
        ("data/scenes/drop.json", "restitution 0", ("set", "/interactions/0/restitution", 0)),
        ("data/scenes/drop.json", "both time-step forms", ("set", "/time_step", {"seconds": 1e-5, "rayleigh_fraction": 0.2})),
        ("data/scenes/jkr_pile.json", "threads above 1024", ("set", "/threads", 2000)),
        ("data/scenes/drop.json", "duration of the wrong type", ("set", "/duration", "0.6")),
        ("data/scenes/drop.json", "position of 2 components", ("set", "/particles/0/position", [0, 0.05])),
        ("data/scenes/drop.json", "unknown rolling model", ("set", "/interactions/1/rolling", "type_b")),
        ("data/scenes/drop.json", "surface energy without jkr", ("add", "/interactions/0", "surface_energy", 0.1)),
        ("data/scenes/drop.json", "rolling friction without a rolling model", ("add", "/interactions/0", "rolling_friction", 0.1)),
        ("data/scenes/drop.json", "outputs without interval", ("del", "/outputs/interval")),
        ("data/scenes/drop.json", "wall_quad_size without vtk", ("set", "/outputs/vtk", False)),
        ("data/scenes/drop.json", "tracked particles without energy_csv", ("set", "/outputs/energy_csv", False)),
        ("data/scenes/drop.json", "unknown vtk_format", ("add", "/outputs", "vtk_format", "hex")),
        ("data/scenes/drop.json", "contact_pairs_csv not a boolean", ("add", "/outputs", "contact_pairs_csv", "yes")),
        ("data/scenes/drop.json", "unknown particle key", ("add", "/particles/0", "colour", "red")),
        ("data/scenes/jkr_pile.json", "no particles, clumps or factories", ("del", "/factories")),
        ("data/scenes/seed_drop.json", "template with spheres and builtin",
         ("add", "/templates/0", "spheres", [{"center": [0, 0, 0], "radius": 0.001}])),
        ("data/scenes/seed_drop.json", "orientation and axis_angle_deg", ("add", "/clumps/0", "orientation", [1, 0, 0, 0])),
        ("data/scenes/jkr_pile.json", "scaling factor below 1", ("set", "/scaling/factor", 0.5)),
        ("data/scenes/jkr_pile.json", "seed not an integer", ("set", "/seed", 1.5)),
        ("data/scenes/jkr_pile.json", "update_steps below 1", ("set", "/factories/0/update_steps", 0)),
        ("data/scenes/drop.json", "unknown periodic axis", ("add", "", "periodic", [{"axis": "w", "lo": 0, "hi": 1}])),
    ],
    "demcal.parameter-set/1": [
        ("experiments/paper/quick/parameters.json", "unknown key \"$schema\"", ("add", "", "$schema", DOLLAR_SCHEMA)),
        ("experiments/paper/quick/parameters.json", "required key contact_model removed", ("del", "/contact_model")),
        ("experiments/paper/quick/parameters.json", "unknown contact model", ("set", "/contact_model", "linear-spring")),
        ("experiments/paper/quick/parameters.json", "scaling_factor below 1", ("set", "/scaling_factor", 0.5)),
        ("experiments/paper/quick/parameters.json", "value of the wrong type", ("set", "/parameters/0/value", "1833")),
        ("experiments/paper/quick/parameters.json", "not the quantity's SI unit", ("set", "/parameters/0/unit", "g/cm^3")),
        ("experiments/paper/quick/parameters.json", "unknown source", ("set", "/parameters/0/source", "guessed")),
        ("experiments/paper/quick/parameters.json", "name without a scope", ("set", "/parameters/0/name", "density")),
        ("experiments/paper/quick/parameters.json", "unknown quantity", ("set", "/parameters/0/name", "powder.colour")),
        ("experiments/paper/quick/parameters.json", "required stage removed", ("del", "/parameters/0/stage")),
        ("experiments/paper/quick/parameters.json", "unknown parameter key", ("add", "/parameters/0", "comment", "x")),
        ("experiments/paper/quick/parameters.json", "restitution 0 (the range is open)", ("set", "/parameters/9/value", 0)),
        ("experiments/paper/quick/parameters.json", "poisson_ratio 0.5", ("set", "/parameters/1/value", 0.5)),
        ("experiments/paper/quick/parameters.json", "range of one number", ("set", "/parameters/9/range", [0.1])),
        ("experiments/paper/quick/parameters.json", "interval with an empty kind",
         ("add", "/parameters/9", "interval", {"low": 0.3, "high": 0.4, "kind": ""})),
        ("experiments/paper/quick/parameters.json", "unknown provenance key", ("add", "/provenance", "host", "x")),
        ("experiments/paper/quick/parameters.json", "seeds of the wrong type", ("set", "/provenance/seeds", ["1"])),
    ],
    "demcal.measurements/1": [
        ("docs/closing-the-loop.md", "unknown key \"$schema\"", ("add", "", "$schema", DOLLAR_SCHEMA)),
        ("docs/closing-the-loop.md", "required key records removed", ("del", "/records")),
        ("docs/closing-the-loop.md", "required key schema removed", ("del", "/schema")),
        ("docs/closing-the-loop.md", "no records", ("set", "/records", [])),
        ("docs/closing-the-loop.md", "value and replicates", ("add", "/records/0", "value", 8.0)),
        ("docs/closing-the-loop.md", "zero uncertainty", ("set", "/records/1/uncertainty", 0)),
        ("docs/closing-the-loop.md", "one replicate without uncertainty", ("set", "/records/0/replicates", [8.1])),
        ("docs/closing-the-loop.md", "value without uncertainty", ("del", "/records/1/uncertainty")),
        ("docs/closing-the-loop.md", "unknown unit", ("set", "/units/drop_height", "furlong")),
        ("docs/closing-the-loop.md", "test of the wrong type", ("set", "/records/0/test", 5)),
        ("docs/closing-the-loop.md", "condition of the wrong type", ("set", "/records/0/conditions/drop_height", "150")),
        ("docs/closing-the-loop.md", "unknown record key", ("add", "/records/0", "operator", "x")),
    ],
    "demcal.repose-geometry/1": [
        ("data/geometry/ft104b_repose.json", "unknown key \"$schema\"", ("add", "", "$schema", DOLLAR_SCHEMA)),
        ("data/geometry/ft104b_repose.json", "required key nozzle_height_mm removed", ("del", "/nozzle_height_mm")),
        ("data/geometry/ft104b_repose.json", "zero plate diameter", ("set", "/base_plate_diameter_mm", 0)),
        ("data/geometry/ft104b_repose.json", "length above 1e4 mm", ("set", "/funnel_top_diameter_mm", 20000)),
        ("data/geometry/ft104b_repose.json", "length of the wrong type", ("set", "/funnel_height_mm", "55.4")),
        ("data/geometry/ft104b_repose.json", "empty source", ("set", "/source", "")),
        ("data/geometry/ft104b_repose.json", "another version", ("set", "/schema", "demcal.repose-geometry/2")),
    ],
    "demcal.coating-pot/1": [
        ("data/geometry/coating_pot.json", "unknown key \"$schema\"", ("add", "", "$schema", DOLLAR_SCHEMA)),
        ("data/geometry/coating_pot.json", "required key profile_mm removed", ("del", "/profile_mm")),
        ("data/geometry/coating_pot.json", "required key name removed", ("del", "/name")),
        ("data/geometry/coating_pot.json", "a profile of one point", ("set", "/profile_mm", [[0, 25]])),
        ("data/geometry/coating_pot.json", "radius below 1 mm", ("set", "/profile_mm/0/1", 0.5)),
        ("data/geometry/coating_pot.json", "height above 1e4 mm", ("set", "/profile_mm/3/0", 20000)),
        ("data/geometry/coating_pot.json", "height of the wrong type", ("set", "/profile_mm/0/0", "0")),
        ("data/geometry/coating_pot.json", "a point of three numbers", ("set", "/profile_mm/1", [120, 25, 0])),
    ],
}

# ---------------------------------------------------------------------------------------- helpers


def json_path(parts):
    """$.tests.rebound.drop_height, $.parameters[3].value, $.fixed["seed.density"]."""
    out = "$"
    for p in parts:
        if isinstance(p, int):
            out += "[{}]".format(p)
        elif re.match(r"^[A-Za-z_][A-Za-z0-9_]*$", str(p)):
            out += "." + str(p)
        else:
            out += "[{}]".format(json.dumps(str(p)))
    return out


def schema_file_name(fmt):
    """demcal.campaign/1 -> campaign.schema.json; a later version N -> campaign.vN.schema.json."""
    name, version = fmt[len("demcal."):].split("/")
    return name + (".schema.json" if version == "1" else ".v{}.schema.json".format(version))


def strip_comments(text):
    """The text without // comments outside strings (the docs annotate JSON that way)."""
    out, in_string, escaped, k = [], False, False, 0
    while k < len(text):
        c = text[k]
        if in_string:
            out.append(c)
            if escaped:
                escaped = False
            elif c == "\\":
                escaped = True
            elif c == '"':
                in_string = False
        elif c == '"':
            in_string = True
            out.append(c)
        elif text.startswith("//", k):
            while k < len(text) and text[k] != "\n":
                k += 1
            continue
        else:
            out.append(c)
        k += 1
    return "".join(out)


def format_of(doc):
    if isinstance(doc, dict) and isinstance(doc.get("schema"), str) and FORMAT_RE.match(doc["schema"]):
        return doc["schema"]
    return None


def embedded(node, path=()):
    """(path, document) of every object below the top that names a demcal format."""
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else []
    for key, value in items:
        if format_of(value):
            yield path + (key,), value
        else:
            yield from embedded(value, path + (key,))


def walk(root, dirs, suffix):
    for top in dirs:
        for base, subdirs, files in os.walk(os.path.join(root, top)):
            subdirs[:] = sorted(d for d in subdirs if d not in SKIP_DIRS)
            for f in sorted(files):
                if f.endswith(suffix):
                    yield os.path.relpath(os.path.join(base, f), root).replace(os.sep, "/")


def pointer_parts(pointer):
    if pointer == "":
        return []
    if not pointer.startswith("/"):
        raise ValueError("JSON pointer '{}' must start with '/'".format(pointer))
    return [p.replace("~1", "/").replace("~0", "~") for p in pointer[1:].split("/")]


def resolve(doc, parts):
    node = doc
    for p in parts:
        if isinstance(node, list):
            node = node[int(p)]
        elif isinstance(node, dict):
            node = node[p]
        else:
            raise KeyError(p)
    return node


def mutate(doc, op):
    """A mutated deep copy of doc; KeyError/IndexError/ValueError if the op does not apply."""
    out = copy.deepcopy(doc)
    kind = op[0]
    parts = pointer_parts(op[1])
    if kind == "add":
        target = resolve(out, parts)
        if not isinstance(target, dict) or op[2] in target:
            raise KeyError("'{}' cannot be added at '{}'".format(op[2], op[1]))
        target[op[2]] = op[3]
        return out
    if not parts:
        raise ValueError("'{}' needs a path below the top".format(kind))
    parent = resolve(out, parts[:-1])
    key = int(parts[-1]) if isinstance(parent, list) else parts[-1]
    parent[key]  # raises when absent
    if kind == "set":
        parent[key] = op[2]
    elif kind == "del":
        del parent[key]
    else:
        raise ValueError("unknown operation '{}'".format(kind))
    return out


def describe(error):
    message = error.message if len(error.message) <= 240 else error.message[:237] + "..."
    return "{}: {}".format(json_path(error.absolute_path), message)


# ------------------------------------------------------------------------------------------ checks


class Check:
    def __init__(self, root):
        self.root = root
        self.failures = []
        self.validators = {}  # format -> validator
        self.schema_files = {}  # format -> file
        self.examples = {}  # format -> [(label, document)]
        self.counts = {}  # format -> {"files": n, "embedded": n, "snippets": n}

    def fail(self, text):
        self.failures.append(text)
        print("FAIL " + text)

    def load_schemas(self):
        directory = os.path.join(self.root, SCHEMA_DIR)
        files = sorted(f for f in os.listdir(directory) if f.endswith(".schema.json")) if os.path.isdir(directory) else []
        if not files:
            self.fail("{}: no *.schema.json files".format(SCHEMA_DIR))
        loaded = []  # (file, schema)
        store = {}  # $id -> schema: what a relative "$ref" to another schema file resolves to
        for f in files:
            rel = os.path.join(SCHEMA_DIR, f)
            try:
                with open(os.path.join(directory, f), encoding="utf-8") as stream:
                    schema = json.load(stream)
                Draft202012Validator.check_schema(schema)
            except (ValueError, SchemaError) as e:
                self.fail("{}: not a valid draft 2020-12 schema: {}".format(rel, str(e).splitlines()[0]))
                continue
            if schema.get("$schema") != "https://json-schema.org/draft/2020-12/schema":
                self.fail("{}: \"$schema\" must be https://json-schema.org/draft/2020-12/schema".format(rel))
            schema_id = schema.get("$id")
            if not isinstance(schema_id, str) or not schema_id.endswith("/" + f):
                self.fail("{}: \"$id\" must end with /{}".format(rel, f))
                continue
            if loaded and urljoin(schema_id, ".") != urljoin(loaded[0][1]["$id"], "."):
                # "x.schema.json#/..." must mean the file next to it, for the editors and for this check
                self.fail("{}: \"$id\" {} is not in {}, the base of the others".format(
                    rel, schema_id, urljoin(loaded[0][1]["$id"], ".")))
                continue
            store[schema_id] = schema
            loaded.append((f, schema))
        self.store = store
        for f, schema in loaded:
            rel = os.path.join(SCHEMA_DIR, f)
            resolver = self.resolver(schema)
            self.check_refs(rel, schema, schema["$id"], resolver)
            if f == COMMON_SCHEMA:
                if set(schema) - COMMON_KEYS:
                    self.fail("{}: holds shared $defs only, no keywords that would validate a document: {}".format(
                        rel, ", ".join(sorted(set(schema) - COMMON_KEYS))))
                continue
            fmt = self.declared_format(schema, resolver)
            if fmt is None:
                self.fail("{}: cannot tell its format (no \"schema\" const at its top or in the definition its top "
                          "\"$ref\" names)".format(rel))
                continue
            if schema_file_name(fmt) != f:
                self.fail("{}: describes {}, so it must be named {}".format(rel, fmt, schema_file_name(fmt)))
            self.validators[fmt] = Draft202012Validator(schema, resolver=resolver)
            self.schema_files[fmt] = rel

    def resolver(self, schema):
        """A resolver that finds every schema file by its $id and never goes to the network."""
        def no_network(uri):
            raise ValueError("{} is not one of the schema files in {} (check_schemas fetches nothing)".format(uri, SCHEMA_DIR))
        return RefResolver(base_uri=schema["$id"], referrer=schema, store=self.store,
                           handlers={"http": no_network, "https": no_network, "file": no_network})

    def check_refs(self, rel, node, base, resolver, path=()):
        """Fails on every "$ref" below node that does not resolve (base: the URI it is relative to)."""
        if isinstance(node, dict):
            if isinstance(node.get("$id"), str) and path:
                base = urljoin(base, node["$id"])
            ref = node.get("$ref")
            if isinstance(ref, str):
                try:
                    resolver.resolve(urljoin(base, ref))
                except RefResolutionError as e:
                    self.fail("{} at {}: \"$ref\": \"{}\" does not resolve: {}".format(
                        rel, json_path(path), ref, str(e).splitlines()[0] if str(e) else type(e).__name__))
            for key, value in node.items():
                self.check_refs(rel, value, base, resolver, path + (key,))
        elif isinstance(node, list):
            for k, value in enumerate(node):
                self.check_refs(rel, value, base, resolver, path + (k,))

    @staticmethod
    def declared_format(schema, resolver):
        node = schema
        ref = node.get("$ref")
        if isinstance(ref, str):
            try:
                node = resolver.resolve(urljoin(schema["$id"], ref))[1]
            except RefResolutionError:
                return None
        value = node.get("properties", {}).get("schema", {}).get("const") if isinstance(node, dict) else None
        return value if isinstance(value, str) and FORMAT_RE.match(value) else None

    def source_formats(self):
        found = set()
        for top in ("include", "src"):
            for base, subdirs, files in os.walk(os.path.join(self.root, top)):
                subdirs[:] = [d for d in subdirs if d not in SKIP_DIRS]
                for f in files:
                    if f.endswith((".hpp", ".cpp", ".h")):
                        with open(os.path.join(base, f), encoding="utf-8", errors="replace") as stream:
                            found.update(SOURCE_FORMAT_RE.findall(stream.read()))
        return found

    def add_example(self, fmt, label, doc, kind):
        self.examples.setdefault(fmt, []).append((label, doc))
        self.counts.setdefault(fmt, {"files": 0, "embedded": 0, "snippets": 0})[kind] += 1

    def collect_examples(self):
        for rel in walk(self.root, EXAMPLE_DIRS, ".json"):
            try:
                with open(os.path.join(self.root, rel), encoding="utf-8") as stream:
                    doc = json.load(stream)
            except ValueError as e:
                print("note: {} is not JSON ({}); skipped".format(rel, str(e).splitlines()[0]))
                continue
            fmt = format_of(doc)
            if fmt:
                self.add_example(fmt, rel, doc, "files")
            else:
                for path, sub in embedded(doc):
                    self.add_example(format_of(sub), rel + " at " + json_path(path), sub, "embedded")
        markdown = list(walk(self.root, EXAMPLE_DIRS, ".md"))
        if os.path.isfile(os.path.join(self.root, "README.md")):
            markdown.append("README.md")
        for rel in markdown:
            with open(os.path.join(self.root, rel), encoding="utf-8") as stream:
                text = stream.read()
            for block, match in enumerate(re.finditer(r"^```[a-z]*\n(.*?)^```", text, re.S | re.M), 1):
                try:
                    doc = json.loads(strip_comments(match.group(1)))
                except ValueError:
                    continue
                fmt = format_of(doc)
                if fmt:
                    line = text.count("\n", 0, match.start()) + 1
                    self.add_example(fmt, "{} (JSON block at line {})".format(rel, line), doc, "snippets")

    def validate_examples(self):
        self.valid = {}
        for fmt, examples in sorted(self.examples.items()):
            validator = self.validators.get(fmt)
            if validator is None:
                continue
            for label, doc in examples:
                try:
                    errors = sorted(validator.iter_errors(doc), key=lambda e: [str(p) for p in e.absolute_path])
                except RefResolutionError as e:
                    self.fail("{} ({}): not checked, {} has a \"$ref\" that does not resolve: {}".format(
                        label, fmt, self.schema_files[fmt], e))
                    continue
                for e in errors[:10]:
                    self.fail("{} ({}): {}".format(label, fmt, describe(e)))
                if len(errors) > 10:
                    self.fail("{}: {} more errors".format(label, len(errors) - 10))
                if not errors:
                    self.valid.setdefault(fmt, []).append((label, doc))

    def base_example(self, fmt, where):
        for label, doc in self.examples.get(fmt, []):
            if label == where or label.startswith(where + " (JSON block"):
                return doc
        return None

    def check_negatives(self):
        self.rejected = {}
        for fmt, cases in sorted(NEGATIVES.items()):
            validator = self.validators.get(fmt)
            if validator is None:
                continue
            skipped = {}  # example -> negative cases not run because the example itself is invalid
            for where, what, op in cases:
                base = self.base_example(fmt, where)
                if base is None:
                    self.fail("negative case '{}' ({}): no {} example {}".format(what, fmt, fmt, where))
                    continue
                if not any(doc is base for _, doc in self.valid.get(fmt, [])):  # validate_examples said why
                    skipped[where] = skipped.get(where, 0) + 1
                    continue
                try:
                    broken = mutate(base, op)
                except (KeyError, IndexError, ValueError, TypeError) as e:
                    self.fail("negative case '{}' ({}): {} {} does not apply to {}: {}".format(what, fmt, op[0], op[1], where, e))
                    continue
                try:
                    accepted = validator.is_valid(broken)
                except RefResolutionError as e:
                    self.fail("negative case '{}' ({}): not run, a \"$ref\" does not resolve: {}".format(what, fmt, e))
                    continue
                if accepted:
                    self.fail("{} accepts a broken copy of {}: {} ({} {})".format(
                        self.schema_files[fmt], where, what, op[0], op[1] or "/"))
                else:
                    self.rejected[fmt] = self.rejected.get(fmt, 0) + 1
            for where, n in sorted(skipped.items()):
                self.fail("{} negative case(s) of {} not run: the example is not valid itself".format(n, where))

    def run(self):
        self.load_schemas()
        self.collect_examples()
        formats = self.source_formats() | set(self.examples)
        for fmt in sorted(formats - set(self.validators)):
            self.fail("{} has no schema ({} expected)".format(fmt, os.path.join(SCHEMA_DIR, schema_file_name(fmt))))
        for fmt in sorted(set(self.validators) - self.source_formats()):
            print("note: {} describes {}, which no C++ source defines".format(self.schema_files[fmt], fmt))
        self.validate_examples()
        self.check_negatives()
        for fmt in sorted(set(self.validators)):
            counts = self.counts.get(fmt, {"files": 0, "embedded": 0, "snippets": 0})
            total = sum(counts.values())
            valid = len(self.valid.get(fmt, []))
            cases = len(NEGATIVES.get(fmt, []))
            if cases < 2:
                self.fail("{}: {} negative cases; at least 2 are required".format(fmt, cases))
            print("{}: {}/{} examples valid ({} files, {} embedded, {} doc blocks), {}/{} negatives rejected ({})".format(
                fmt, valid, total, counts["files"], counts["embedded"], counts["snippets"], self.rejected.get(fmt, 0), cases,
                self.schema_files[fmt]))
        if self.failures:
            print("check_schemas: {} failure(s)".format(len(self.failures)))
            return 1
        print("check_schemas: ok")
        return 0


def main(argv):
    if len(argv) != 2:
        print(__doc__.strip().splitlines()[2])
        return 2
    return Check(os.path.abspath(argv[1])).run()


if __name__ == "__main__":
    sys.exit(main(sys.argv))
