#!/usr/bin/env python3
"""Generate the wire schema of the armlcm types for the bounded checker.

lcm-gen's C decoders trust the bytes: a negative or huge array count goes
straight into malloc, and a string is not checked for its terminator. Every
decoder that takes outside bytes therefore runs armlcm_wire's aw_check first,
which walks the bytes with the tables generated here (one aw_struct_t per
.lcm file) and enforces the maxima, enums and ranges the .lcm files declare.

Conventions this script enforces on lcmtypes/*.lcm (it fails the build
otherwise):
  - one struct per file, named like the file;
  - every field has a trailing // comment (its unit);
  - a variable-length array dimensioned by n_xxx needs a const MAX_XXX in the
    same struct; only one dimension per array;
  - "[enum PREFIX]" in a field's comment restricts it to the struct's
    constants PREFIX*; "[enum PREFIX of other_t]" to another struct's;
  - "[range LO HI]" restricts a number to [LO, HI] (LO/HI may be MAX_ names).

usage: armlcm_schema_gen.py OUT_DIR file.lcm...   (writes armlcm_schema.c)
"""
import os
import re
import sys

PRIM = {
    "int8_t": ("AW_I8", 1), "int16_t": ("AW_I16", 2), "int32_t": ("AW_I32", 4),
    "int64_t": ("AW_I64", 8), "byte": ("AW_BYTE", 1), "boolean": ("AW_BOOL", 1),
    "float": ("AW_F32", 4), "double": ("AW_F64", 8), "string": ("AW_STRING", None),
}
STRING_MAX = 256  # bytes including the terminator; keep equal to AW_STRING_MAX


def die(msg):
    sys.stderr.write("armlcm_schema_gen: " + msg + "\n")
    sys.exit(1)


def parse(path):
    text = open(path, encoding="utf-8").read()
    text = re.sub(r"/\*.*?\*/", lambda m: "\n" * m.group(0).count("\n"), text, flags=re.S)
    package = None
    name = None
    consts = {}
    fields = []
    depth = 0
    for lineno, raw in enumerate(text.split("\n"), 1):
        code, _, comment = raw.partition("//")
        code = code.strip()
        where = "%s:%d" % (path, lineno)
        if not code:
            continue
        m = re.fullmatch(r"package\s+(\w+)\s*;", code)
        if m:
            package = m.group(1)
            continue
        m = re.fullmatch(r"struct\s+(\w+)\s*(\{)?", code)
        if m:
            if name:
                die(where + ": one struct per file")
            name = m.group(1)
            depth = 1 if m.group(2) else 0
            continue
        if code == "{":
            depth += 1
            continue
        if code == "}":
            depth -= 1
            continue
        m = re.fullmatch(r"const\s+(\w+)\s+(\w+)\s*=\s*(-?[0-9.eE+]+)\s*;", code)
        if m:
            consts[m.group(2)] = float(m.group(3)) if m.group(1) in ("float", "double") else int(m.group(3))
            continue
        m = re.fullmatch(r"([\w.]+)\s+(\w+)\s*(\[\s*(\w+)\s*\])?\s*;", code)
        if not m:
            die(where + ": cannot parse '%s'" % code)
        if not comment.strip():
            die(where + ": field %s has no comment with its unit" % m.group(2))
        ftype = m.group(1).split(".")[-1]
        fields.append({"type": ftype, "name": m.group(2), "dim": m.group(4), "comment": comment.strip(),
                       "where": where})
    if package != "armlcm":
        die(path + ": package must be armlcm")
    if not name or os.path.basename(path) != name + ".lcm":
        die(path + ": the struct must be named like the file")
    return {"name": name, "consts": consts, "fields": fields}


def resolve(structs):
    by_name = {s["name"]: s for s in structs}
    for s in structs:
        names = [f["name"] for f in s["fields"]]
        for f in s["fields"]:
            f["enum"] = None
            f["range"] = None
            if f["type"] not in PRIM and f["type"] not in by_name:
                die(f["where"] + ": unknown type " + f["type"])
            d = f["dim"]
            f["fixed"] = 0
            f["count_field"] = -1
            f["max"] = 1
            if d is not None:
                if re.fullmatch(r"[0-9]+", d):
                    f["fixed"] = int(d)
                    f["max"] = int(d)
                else:
                    if d not in names or names.index(d) > names.index(f["name"]):
                        die(f["where"] + ": count field %s must come before %s" % (d, f["name"]))
                    cnt = s["fields"][names.index(d)]
                    if cnt["type"] not in ("int8_t", "int16_t", "int32_t") or cnt["dim"]:
                        die(f["where"] + ": count field %s must be a scalar int8/16/32" % d)
                    mx = "MAX_" + re.sub(r"^n_", "", d).upper()
                    if mx not in s["consts"]:
                        die(f["where"] + ": variable array %s needs const %s" % (f["name"], mx))
                    f["count_field"] = names.index(d)
                    f["max"] = s["consts"][mx]
                    cnt["range"] = (0, f["max"]) if cnt["range"] is None else cnt["range"]
            m = re.search(r"\[enum\s+(\w+)(?:\s+of\s+(\w+))?\]", f["comment"])
            if m:
                src = by_name.get(m.group(2), None) if m.group(2) else s
                if src is None:
                    die(f["where"] + ": unknown struct " + m.group(2))
                vals = sorted({v for k, v in src["consts"].items() if k.startswith(m.group(1))})
                if not vals:
                    die(f["where"] + ": no constants %s*" % m.group(1))
                f["enum"] = vals
            m = re.search(r"\[range\s+(\S+)\s+(\S+)\]", f["comment"])
            if m:
                def num(t):
                    return s["consts"][t] if t in s["consts"] else float(t)
                f["range"] = (num(m.group(1)), num(m.group(2)))
    return by_name


def sizes(s, by_name, memo):
    if s["name"] in memo:
        return memo[s["name"]]
    total = 0
    leaves = 0
    for f in s["fields"]:
        n = f["max"]
        if f["type"] == "string":
            total += (4 + STRING_MAX) * n
            leaves += n
        elif f["type"] in PRIM:
            total += PRIM[f["type"]][1] * n
            leaves += n
        else:
            sub_total, sub_leaves = sizes(by_name[f["type"]], by_name, memo)
            total += sub_total * n
            leaves += sub_leaves * n
    memo[s["name"]] = (total, leaves)
    return memo[s["name"]]


def c_str(t):
    return '"' + t.replace("\\", "\\\\").replace('"', '\\"') + '"'


def emit(structs, by_name, out):
    memo = {}
    order = []
    seen = set()

    def visit(s):
        if s["name"] in seen:
            return
        seen.add(s["name"])
        for f in s["fields"]:
            if f["type"] in by_name:
                visit(by_name[f["type"]])
        order.append(s)
    for s in sorted(structs, key=lambda x: x["name"]):
        visit(s)

    L = []
    L.append("/* Generated by lcmtypes/armlcm_schema_gen.py from the lcmtypes .lcm files. Do not edit. */")
    L.append('#include "armlcm_wire.h"')
    for s in order:
        L.append('#include "lcmtypes/armlcm_%s.h"' % s["name"])
    L.append("")
    for s in order:
        n = s["name"]
        for f in s["fields"]:
            if f["enum"]:
                L.append("static const int64_t enum_%s_%s[] = {%s};" % (n, f["name"], ", ".join("%d" % v for v in f["enum"])))
        L.append("static const aw_field_t fields_%s[] = {" % n)
        for f in s["fields"]:
            kind = PRIM[f["type"]][0] if f["type"] in PRIM else "AW_STRUCT"
            sub = "&armlcm_schema_%s" % f["type"] if kind == "AW_STRUCT" else "0"
            enum = ("%d, enum_%s_%s" % (len(f["enum"]), n, f["name"])) if f["enum"] else "0, 0"
            rng = ("1, %r, %r" % (float(f["range"][0]), float(f["range"][1]))) if f["range"] else "0, 0.0, 0.0"
            L.append("    {%s, %s, %s, %d, %d, %d, %d, %s, %s, %s}," % (
                c_str(f["name"]), kind, sub, 1 if f["dim"] is not None else 0, f["fixed"], f["count_field"],
                f["max"], enum, rng, c_str(f["comment"])))
        L.append("};")
        total, leaves = sizes(s, by_name, memo)
        L.append("const aw_struct_t armlcm_schema_%s = {%s, %d, fields_%s, %d, %d};" % (
            n, c_str(n), len(s["fields"]), n, total, leaves))
        L.append("")
    for s in order:
        n = s["name"]
        t = "armlcm_" + n
        L.append("static int64_t w_hash_%s(void) { return __%s_get_hash(); }" % (n, t))
        L.append("static int w_decode_%s(const void *b, int o, int l, void *m) { return %s_decode(b, o, l, (%s *)m); }" % (n, t, t))
        L.append("static int w_encode_%s(void *b, int o, int l, const void *m) { return %s_encode(b, o, l, (const %s *)m); }" % (n, t, t))
        L.append("static int w_size_%s(const void *m) { return %s_encoded_size((const %s *)m); }" % (n, t, t))
        L.append("static int w_cleanup_%s(void *m) { return %s_decode_cleanup((%s *)m); }" % (n, t, t))
    L.append("")
    L.append("const aw_type_t armlcm_types[] = {")
    for s in sorted(structs, key=lambda x: x["name"]):
        n = s["name"]
        total, _ = sizes(s, by_name, memo)
        L.append("    {\"armlcm.%s\", &armlcm_schema_%s, w_hash_%s, sizeof(armlcm_%s), %d, w_decode_%s, w_encode_%s, w_size_%s, w_cleanup_%s}," % (
            n, n, n, n, total + 8, n, n, n, n))
    L.append("};")
    L.append("const int armlcm_n_types = (int)(sizeof armlcm_types / sizeof armlcm_types[0]);")
    tmp = os.path.join(out, "armlcm_schema.c.tmp")
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write("\n".join(L) + "\n")
    os.replace(tmp, os.path.join(out, "armlcm_schema.c"))

    H = ["/* Generated by lcmtypes/armlcm_schema_gen.py. Do not edit. */",
         "#ifndef ARMLCM_SCHEMA_H", "#define ARMLCM_SCHEMA_H", '#include "armlcm_wire.h"']
    for s in order:
        H.append("extern const aw_struct_t armlcm_schema_%s;" % s["name"])
    H.append("#endif")
    tmp = os.path.join(out, "armlcm_schema.h.tmp")
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write("\n".join(H) + "\n")
    os.replace(tmp, os.path.join(out, "armlcm_schema.h"))


def main():
    if len(sys.argv) < 3:
        die("usage: armlcm_schema_gen.py OUT_DIR file.lcm...")
    structs = [parse(p) for p in sys.argv[2:]]
    by_name = resolve(structs)
    emit(structs, by_name, sys.argv[1])


if __name__ == "__main__":
    main()
