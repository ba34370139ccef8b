#!/usr/bin/env python3
"""Generates allocation-free wire checks of LCM encodings from .lcm files.

    gen_wire_checks.py --header OUT.h --source OUT.c a_t.lcm b_t.lcm ...

LCM 1.3.1's generated decoders trust the length fields of a message: the C++
decoder of a string computes `len - 1` on the wire's int32 (0x80000000 reads
2 GiB past the buffer) and the C decoders allocate whatever an array size
claims before they look at the buffer. Every process therefore runs the
check generated here over the raw bytes before any generated decoder sees
them. The check walks the encoding in field order exactly as lcm-gen lays it
out and refuses: a buffer shorter than the layout, a wrong fingerprint, a
buffer over twice the largest valid encoding (not a message plus a few
stray bytes; refused unread), a size field that is negative
or above its declared maximum, a string whose length is outside 1..max+1 or
that is not NUL-terminated (or holds an embedded NUL, which the C and C++
decoders read differently), and bytes after the last field.

Maxima come from the .lcm files (see the convention in lcmtypes/README or the
header comment of every .lcm file):
  * an integer field used as an array size names its maximum in its trailing
    comment: `// <= MAX_X` or `// 1 .. MAX_X` (a const of the same struct or a
    decimal literal);
  * a string field's maximum length in bytes (without the NUL) is the
    `<= NAME` of its trailing comment, else the struct's const MAX_STRING.
A field without a maximum fails the build: there is no unbounded input.

The fingerprint is computed as lcm-gen computes it (hash over member names,
primitive type names and dimensions, then the recursive combination with
nested types); the unit tests compare it with the generated C bindings.
"""

import argparse
import re
import sys

import gen_wire_json

PRIMITIVE_SIZE = {
    "int8_t": 1, "int16_t": 2, "int32_t": 4, "int64_t": 8,
    "byte": 1, "boolean": 1, "float": 4, "double": 8,
}
INTEGER = {"int8_t", "int16_t", "int32_t", "int64_t"}
PRIMITIVES = set(PRIMITIVE_SIZE) | {"string"}
MASK64 = (1 << 64) - 1

# Reason names in enum order; status types carry one counter per non-OK reason.
REASONS = ["ok", "short", "fingerprint", "oversize", "size_field", "string", "trailing"]
COUNTER_FIELD = "wire_rejected"


class GenError(Exception):
    pass


class Member:
    def __init__(self, typ, name, dims, comment, line):
        self.type = typ          # primitive name or struct short name
        self.name = name
        self.dims = dims         # list of (mode, text): mode 0 const, 1 variable
        self.comment = comment
        self.line = line


class Struct:
    def __init__(self, package, name, path):
        self.package = package
        self.name = name
        self.path = path
        self.members = []
        self.consts = {}


def strip_block_comments(text):
    return re.sub(r"/\*.*?\*/", lambda m: "\n" * m.group(0).count("\n"), text, flags=re.S)


def parse_file(path):
    """Statements end at ';', '{' or '}', wherever they fall on a line; a
    member's trailing comment is the // comment of the line its ';' is on."""
    text = strip_block_comments(open(path, encoding="utf-8").read())
    structs = []
    state = {"package": "", "cur": None}

    def statement(code, comment, where, end):
        code = " ".join(code.split())
        cur = state["cur"]
        if end == "{":
            m = re.match(r"struct\s+(\w+)$", code)
            if not m or cur is not None:
                raise GenError("%s: expected `struct name {`, got %r" % (where, code))
            state["cur"] = Struct(state["package"], m.group(1), path)
            structs.append(state["cur"])
            return
        if end == "}":
            if code or cur is None:
                raise GenError("%s: unexpected %r before `}`" % (where, code))
            state["cur"] = None
            return
        if not code:
            return
        m = re.match(r"package\s+(\w+)$", code)
        if m and cur is None:
            state["package"] = m.group(1)
            return
        if cur is None:
            raise GenError("%s: unexpected text outside a struct: %s" % (where, code))
        m = re.match(r"const\s+(\w+)\s+(.*)$", code)
        if m:
            for item in m.group(2).split(","):
                name, _, value = item.partition("=")
                value = value.strip()
                try:
                    cur.consts[name.strip()] = (m.group(1), float(value) if m.group(1) in ("float", "double") else int(value, 0))
                except ValueError:
                    raise GenError("%s: cannot read const value %r" % (where, value))
            return
        m = re.match(r"([\w.]+)\s+(\w+)\s*((?:\[\s*\w+\s*\]\s*)*)$", code)
        if not m:
            raise GenError("%s: cannot parse member: %s" % (where, code))
        typ = m.group(1)
        if "." in typ:
            pkg, _, typ = typ.rpartition(".")
            if pkg != state["package"]:
                raise GenError("%s: type from another package %s" % (where, pkg))
        dims = []
        for d in re.findall(r"\[\s*(\w+)\s*\]", m.group(3)):
            dims.append((0, d) if d.isdigit() else (1, d))
        cur.members.append(Member(typ, m.group(2), dims, comment, where))

    pending = ""
    for lineno, raw in enumerate(text.split("\n"), 1):
        code, _, comment = raw.partition("//")
        where = "%s:%d" % (path, lineno)
        for ch in code:
            if ch in ";{}":
                statement(pending, comment.strip(), where, ch)
                pending = ""
            else:
                pending += ch
        pending += " "
    if pending.strip() or state["cur"] is not None:
        raise GenError("%s: unterminated struct or statement at the end of the file" % path)
    return structs


# ---------------------------------------------------------------- hashing --

def _signed(v):
    v &= MASK64
    return v - (1 << 64) if v >> 63 else v


def hash_update(v, c):
    # lcm-gen: v = ((v<<8) ^ (v>>55)) + c on int64_t, c a (signed) char.
    if c > 127:
        c -= 256
    return _signed(((v << 8) ^ (v >> 55)) + c)


def hash_string(v, s):
    v = hash_update(v, len(s))
    for ch in s.encode():
        v = hash_update(v, ch)
    return v


def base_hash(st):
    v = 0x12345678
    for mem in st.members:
        v = hash_string(v, mem.name)
        if mem.type in PRIMITIVES:
            v = hash_string(v, mem.type)
        v = hash_update(v, len(mem.dims))
        for mode, size in mem.dims:
            v = hash_update(v, mode)
            v = hash_string(v, size)
    return v


def recursive_hash(st, types, parents=()):
    if st.name in parents:
        return 0
    h = base_hash(st) & MASK64
    for mem in st.members:
        if mem.type not in PRIMITIVES:
            h = (h + recursive_hash(types[mem.type], types, parents + (st.name,))) & MASK64
    return ((h << 1) + ((h >> 63) & 1)) & MASK64


# ------------------------------------------------------------- analysis --

def max_of(st, mem, what):
    """The maximum named in a member's trailing comment, or None."""
    m = re.search(r"(?:<=|\.\.)\s*([A-Za-z_]\w*|\d+)", mem.comment)
    if not m:
        return None
    token = m.group(1)
    if token.isdigit():
        return int(token)
    if token not in st.consts:
        raise GenError("%s: %s of %s names %s, which is not a const of %s"
                       % (mem.line, what, mem.name, token, st.name))
    value = st.consts[token][1]
    if not isinstance(value, int) or value < 0:
        raise GenError("%s: %s is not a non-negative integer" % (mem.line, token))
    return value


def analyse(structs):
    types = {s.name: s for s in structs}
    for st in structs:
        names = {}
        st.size_max = {}    # size field name -> maximum
        st.string_max = {}  # string field name -> maximum bytes without the NUL
        for i, mem in enumerate(st.members):
            if mem.name in names:
                raise GenError("%s: duplicate member %s" % (mem.line, mem.name))
            names[mem.name] = i
            if mem.type not in PRIMITIVES and mem.type not in types:
                raise GenError("%s: unknown type %s" % (mem.line, mem.type))
            for mode, size in mem.dims:
                if mode == 1:
                    if size not in names:
                        raise GenError("%s: array size %s is not an earlier member" % (mem.line, size))
                    sm = st.members[names[size]]
                    if sm.type not in INTEGER or sm.dims:
                        raise GenError("%s: array size %s is not an integer scalar" % (mem.line, size))
                    if size not in st.size_max:
                        mx = max_of(st, sm, "size field")
                        if mx is None:
                            raise GenError("%s: size field %s of %s declares no maximum "
                                           "(write `// <= MAX_NAME` after it)" % (sm.line, size, st.name))
                        st.size_max[size] = mx
            if mem.type == "string":
                mx = max_of(st, mem, "string")
                if mx is None and "MAX_STRING" in st.consts:
                    mx = st.consts["MAX_STRING"][1]
                if mx is None:
                    raise GenError("%s: string %s of %s has no maximum length (a `// <= NAME` "
                                   "comment or a const MAX_STRING in the struct)" % (mem.line, mem.name, st.name))
                st.string_max[mem.name] = mx
            if mem.name == COUNTER_FIELD:
                if mem.type != "int64_t" or len(mem.dims) != 1 or mem.dims[0][0] != 0 or \
                        int(mem.dims[0][1]) != len(REASONS) - 1:
                    raise GenError("%s: %s must be int64_t[%d], one counter per reason (%s)"
                                   % (mem.line, COUNTER_FIELD, len(REASONS) - 1, ", ".join(REASONS[1:])))
    # Nesting must be acyclic for a bounded encoding.
    order = []
    state = {}

    def visit(name, stack):
        if state.get(name) == 1:
            raise GenError("recursive type %s" % " -> ".join(stack + [name]))
        if state.get(name) == 2:
            return
        state[name] = 1
        for mem in types[name].members:
            if mem.type in types:
                visit(mem.type, stack + [name])
        state[name] = 2
        order.append(types[name])
    for st in structs:
        visit(st.name, [])
    for st in order:
        st.max_body = 0
        for mem in st.members:
            count = 1
            for mode, size in mem.dims:
                count *= int(size) if mode == 0 else st.size_max[size]
            if mem.type == "string":
                elem = 4 + st.string_max[mem.name] + 1
            elif mem.type in PRIMITIVE_SIZE:
                elem = PRIMITIVE_SIZE[mem.type]
            else:
                elem = types[mem.type].max_body
            st.max_body += count * elem
        if st.max_body + 8 > 2**31 - 1:
            # LCM's decoders take an int length; sizes must also not overflow size_t products.
            raise GenError("%s: the largest encoding of %s (%d bytes) exceeds 2^31-1; lower its maxima"
                           % (st.path, st.name, st.max_body + 8))
        st.fingerprint = recursive_hash(st, types)
    return types, order


# ------------------------------------------------------------ emission --

C_READERS = {"int8_t": "mw_rd8", "int16_t": "mw_rd16", "int32_t": "mw_rd32", "int64_t": "mw_rd64"}


def emit_walk(st, types, out):
    out.append("static memtirl_wire_reason_t mw_walk_%s(mw_cur_t *c)" % st.name)
    out.append("{")
    size_fields = sorted(st.size_max)
    for f in size_fields:
        out.append("    int64_t n_%s = 0;" % f)
    out.append("    memtirl_wire_reason_t r;")
    uses_loop = any(m.dims or m.type not in PRIMITIVE_SIZE for m in st.members)
    if uses_loop:
        out.append("    size_t count;")
    out.append("    (void)r;")
    if uses_loop:
        out.append("    (void)count;")
    for mem in st.members:
        q = '"%s"' % mem.name
        if mem.dims:
            parts = []
            for mode, size in mem.dims:
                parts.append("(size_t)%s" % size if mode == 0 else "(size_t)n_%s" % size)
            out.append("    count = %s;" % " * ".join(parts))
            count = "count"
        else:
            count = None
        if mem.type in PRIMITIVE_SIZE:
            if mem.name in st.size_max:
                out.append("    if ((r = mw_size_field(c, %s, %d, %dLL, &n_%s)) != MEMTIRL_WIRE_OK) return r;"
                           % (q, PRIMITIVE_SIZE[mem.type], st.size_max[mem.name], mem.name))
            else:
                n = "%d" % PRIMITIVE_SIZE[mem.type]
                if count:
                    n = "count * %s" % n
                out.append("    if ((r = mw_skip(c, %s, %s)) != MEMTIRL_WIRE_OK) return r;" % (n, q))
                if PRIMITIVE_SIZE[mem.type] == 1 and any(mode == 1 for mode, _ in mem.dims):
                    out.append("    if (count == 0 && !c->empty_bytes) c->empty_bytes = %s;" % q)
        elif mem.type == "string":
            if count:
                out.append("    for (size_t i = 0; i < count; ++i) {")
                out.append("        mw_push(c, %s, (long long)i);" % q)
                out.append("        if ((r = mw_string(c, NULL, %d)) != MEMTIRL_WIRE_OK) return r;" % st.string_max[mem.name])
                out.append("        mw_pop(c);")
                out.append("    }")
            else:
                out.append("    if ((r = mw_string(c, %s, %d)) != MEMTIRL_WIRE_OK) return r;" % (q, st.string_max[mem.name]))
        else:
            if not count:
                out.append("    count = 1;")
            out.append("    for (size_t i = 0; i < count; ++i) {")
            out.append("        mw_push(c, %s, %s);" % (q, "(long long)i" if mem.dims else "-1"))
            out.append("        if ((r = mw_walk_%s(c)) != MEMTIRL_WIRE_OK) return r;" % mem.type)
            out.append("        mw_pop(c);")
            out.append("    }")
    out.append("    return MEMTIRL_WIRE_OK;")
    out.append("}")
    out.append("")


def emit_sample(st, types, out):
    out.append("static int mw_sample_%s(mw_rng_t *g, uint8_t *buf, size_t cap, size_t *pos)" % st.name)
    out.append("{")
    for f in sorted(st.size_max):
        out.append("    int64_t n_%s = 0;" % f)
    out.append("    size_t count;")
    out.append("    (void)count;")
    for mem in st.members:
        if mem.dims:
            parts = []
            for mode, size in mem.dims:
                parts.append("(size_t)%s" % size if mode == 0 else "(size_t)n_%s" % size)
            out.append("    count = %s;" % " * ".join(parts))
        else:
            out.append("    count = 1;")
        if mem.name in st.size_max:
            out.append("    n_%s = mw_pick(g, %d);" % (mem.name, st.size_max[mem.name]))
            out.append("    if (mw_put(buf, cap, pos, n_%s, %d) != 0) return -1;" % (mem.name, PRIMITIVE_SIZE[mem.type]))
        elif mem.type in PRIMITIVE_SIZE:
            real = 1 if mem.type in ("float", "double") else 0
            out.append("    for (size_t i = 0; i < count; ++i)")
            out.append("        if (mw_put_random(g, buf, cap, pos, %d, %d) != 0) return -1;" % (PRIMITIVE_SIZE[mem.type], real))
        elif mem.type == "string":
            out.append("    for (size_t i = 0; i < count; ++i)")
            out.append("        if (mw_put_string(g, buf, cap, pos, %d) != 0) return -1;" % st.string_max[mem.name])
        else:
            out.append("    for (size_t i = 0; i < count; ++i)")
            out.append("        if (mw_sample_%s(g, buf, cap, pos) != 0) return -1;" % mem.type)
    out.append("    return 0;")
    out.append("}")
    out.append("")


HEADER_TOP = """/* GENERATED by lcmtypes/gen_wire_checks.py from the .lcm files. DO NOT EDIT.
 *
 * Allocation-free checks of LCM encodings, run on every received byte string
 * before a generated decoder touches it (LCM 1.3.1's decoders trust length
 * fields). A check returns MEMTIRL_WIRE_OK when the buffer is exactly one
 * valid encoding of the type: the generated C and C++ decoders then cannot
 * fail, over-read, over-allocate or leak on it. Otherwise it returns the
 * reason and, if err is not NULL, fills it with the reason, the byte offset
 * and a message naming the field. Plain C, so C and C++ processes share it.
 */
#ifndef MEMTIRL_WIRE_CHECK_H
#define MEMTIRL_WIRE_CHECK_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum memtirl_wire_reason {
"""


def generate(structs, types, order):
    nreasons = len(REASONS)
    h = [HEADER_TOP]
    docs = {
        "ok": "one valid encoding of the type",
        "short": "the buffer ends inside a field",
        "fingerprint": "the first 8 bytes are not this type's fingerprint",
        "oversize": "over twice the largest valid encoding: refused without reading it",
        "size_field": "an array size field is negative or above its declared maximum",
        "string": "a string length outside 1..max+1, no terminating NUL, or an embedded NUL",
        "trailing": "bytes after the last field",
    }
    for i, r in enumerate(REASONS):
        h.append("    MEMTIRL_WIRE_%s = %d, /**< %s */" % (r.upper(), i, docs[r]))
    h.append("} memtirl_wire_reason_t;")
    h.append("")
    h.append("/** Number of reasons, MEMTIRL_WIRE_OK included. */")
    h.append("#define MEMTIRL_WIRE_NUM_REASONS %d" % nreasons)
    h.append("/** Length of the %s[] counters of status types: one per reason except OK,\n"
             " *  counter i counts reason i + 1. */" % COUNTER_FIELD)
    h.append("#define MEMTIRL_WIRE_NUM_COUNTERS %d" % (nreasons - 1))
    h.append("")
    h.append("typedef struct memtirl_wire_error {")
    h.append("    memtirl_wire_reason_t reason;")
    h.append("    size_t offset;      /**< byte offset where the check failed */")
    h.append("    char message[256];  /**< e.g. \"learn_request_t.method: string length ... at byte 32\" */")
    h.append("    /** On MEMTIRL_WIRE_OK: the first int8/byte/boolean array of variable size that is empty,")
    h.append("     *  or NULL. LCM 1.3.1's C decoder copies such an array with memcpy(NULL, p, 0)")
    h.append("     *  (undefined behaviour that UBSan reports), so a C receiver must not hand it to the")
    h.append("     *  generated C decoder. C++ decoders use std::vector and are not affected. */")
    h.append("    const char *empty_byte_array;")
    h.append("} memtirl_wire_error_t;")
    h.append("")
    h.append("typedef memtirl_wire_reason_t (*memtirl_wire_check_fn)(const uint8_t *buf, size_t len,")
    h.append("                                                     memtirl_wire_error_t *err);")
    h.append("")
    h.append("/** Kinds of length fields a walk reports (for tests and fuzzers). */")
    h.append("typedef enum memtirl_wire_field_kind {")
    h.append("    MEMTIRL_WIRE_FIELD_SIZE = 1,   /**< an integer that sizes arrays, valid 0..max */")
    h.append("    MEMTIRL_WIRE_FIELD_STRING = 2, /**< a string's int32 length, valid 1..max+1 */")
    h.append("} memtirl_wire_field_kind_t;")
    h.append("/** Called for each length field that passed, with its offset, width in bytes and maximum. */")
    h.append("typedef void (*memtirl_wire_visit_fn)(void *ctx, memtirl_wire_field_kind_t kind, size_t offset,")
    h.append("                                      int bytes, long long max);")
    h.append("typedef memtirl_wire_reason_t (*memtirl_wire_walk_fn)(const uint8_t *buf, size_t len,")
    h.append("                                                    memtirl_wire_error_t *err,")
    h.append("                                                    memtirl_wire_visit_fn visit, void *ctx);")
    h.append("/** Writes a random valid encoding (sizes and strings at random, sometimes at their maxima)\n"
             " *  into buf; returns its length, or 0 when cap is too small. Deterministic in seed. */")
    h.append("typedef size_t (*memtirl_wire_sample_fn)(uint8_t *buf, size_t cap, uint64_t seed);")
    h += gen_wire_json.HEADER_DECL
    h.append("")
    h.append("/** Short lower-case name of a reason (\"short\", \"fingerprint\", ...). */")
    h.append("const char *memtirl_wire_reason_name(memtirl_wire_reason_t reason);")
    h.append("")
    h.append("/** Adds one to the counter of @p reason in a %s[MEMTIRL_WIRE_NUM_COUNTERS] array;\n"
             " *  does nothing for MEMTIRL_WIRE_OK or an unknown reason. */" % COUNTER_FIELD)
    h.append("void memtirl_wire_count(int64_t *counters, memtirl_wire_reason_t reason);")
    h.append("")
    h.append("/** One message type: its checker, fingerprint and largest encoding. */")
    h.append("typedef struct memtirl_wire_type {")
    h.append("    const char *name;            /**< e.g. \"memtirl.learn_request_t\" */")
    h.append("    memtirl_wire_check_fn check;")
    h.append("    int64_t fingerprint;")
    h.append("    size_t max_size;")
    h.append("    memtirl_wire_walk_fn walk;     /**< the check, reporting each length field */")
    h.append("    memtirl_wire_sample_fn sample; /**< random valid encodings */")
    h.append("    memtirl_wire_json_fn json;     /**< a checked encoding as JSON */")
    h.append("} memtirl_wire_type_t;")
    h.append("")
    h.append("/** Every type of the .lcm files, in file order. */")
    h.append("extern const memtirl_wire_type_t memtirl_wire_types[];")
    h.append("extern const size_t memtirl_wire_num_types;")
    h.append("/** The type with this fingerprint, or NULL. */")
    h.append("const memtirl_wire_type_t *memtirl_wire_type_by_fingerprint(int64_t fingerprint);")
    h.append("/** The type of this name (\"memtirl.x_t\" or \"x_t\"), or NULL. */")
    h.append("const memtirl_wire_type_t *memtirl_wire_type_by_name(const char *name);")
    h.append("")
    for st in structs:
        full = "%s.%s" % (st.package, st.name) if st.package else st.name
        h.append("/* %s (%s) */" % (full, st.path.split("/")[-1]))
        h.append("#define MEMTIRL_WIRE_FINGERPRINT_%s ((int64_t)0x%016xULL)" % (st.name, st.fingerprint))
        h.append("#define MEMTIRL_WIRE_MAX_SIZE_%s ((size_t)%d)" % (st.name, st.max_body + 8))
        for f, mx in sorted(st.size_max.items()):
            h.append("#define MEMTIRL_WIRE_MAX_%s_%s %d" % (st.name, f, mx))
        for f, mx in st.string_max.items():
            h.append("#define MEMTIRL_WIRE_MAX_STRING_%s_%s %d" % (st.name, f, mx))
        h.append("memtirl_wire_reason_t memtirl_wire_check_%s(const uint8_t *buf, size_t len,"
                 " memtirl_wire_error_t *err);" % st.name)
        h.append("")
    h.append("/** X-macro over every type: X(memtirl_x_t short name). */")
    h.append("#define MEMTIRL_WIRE_FOR_EACH_TYPE(X) \\")
    h.append(" \\\n".join("    X(%s)" % st.name for st in structs))
    h.append("")
    h.append("#ifdef __cplusplus\n}\n#endif\n#endif")

    c = ["/* GENERATED by lcmtypes/gen_wire_checks.py from the .lcm files. DO NOT EDIT. */",
         "#include \"memtirl/wire_check.h\"",
         "",
         "#include <stdarg.h>",
         "#include <stdio.h>",
         "#include <string.h>",
         "",
         "/* Field path for messages: up to 4 levels of nesting are named. */",
         "#define MW_DEPTH 4",
         "typedef struct mw_cur {",
         "    const uint8_t *p;",
         "    size_t len, pos;",
         "    const char *type;",
         "    const char *name[MW_DEPTH];",
         "    long long index[MW_DEPTH];",
         "    int depth;",
         "    memtirl_wire_error_t *err;",
         "    memtirl_wire_visit_fn visit;",
         "    void *ctx;",
         "    const char *empty_bytes; /* first empty variable int8/byte/boolean array */",
         "} mw_cur_t;",
         "",
         "static void mw_push(mw_cur_t *c, const char *name, long long index)",
         "{",
         "    if (c->depth < MW_DEPTH) {",
         "        c->name[c->depth] = name;",
         "        c->index[c->depth] = index;",
         "    }",
         "    c->depth++;",
         "}",
         "",
         "static void mw_pop(mw_cur_t *c) { c->depth--; }",
         "",
         "#if defined(__GNUC__)",
         "__attribute__((format(printf, 5, 6)))",
         "#endif",
         "static memtirl_wire_reason_t mw_fail(mw_cur_t *c, memtirl_wire_reason_t r, size_t at,",
         "                                     const char *field, const char *fmt, ...)",
         "{",
         "    if (!c->err)",
         "        return r;",
         "    c->err->reason = r;",
         "    c->err->offset = at;",
         "    char path[96];",
         "    int n = snprintf(path, sizeof path, \"%s\", c->type);",
         "    for (int i = 0; i < c->depth && i < MW_DEPTH && n >= 0 && (size_t)n < sizeof path; ++i) {",
         "        if (c->index[i] >= 0)",
         "            n += snprintf(path + n, sizeof path - (size_t)n, \".%s[%lld]\", c->name[i], c->index[i]);",
         "        else",
         "            n += snprintf(path + n, sizeof path - (size_t)n, \".%s\", c->name[i]);",
         "    }",
         "    if (field && n >= 0 && (size_t)n < sizeof path)",
         "        snprintf(path + n, sizeof path - (size_t)n, \".%s\", field);",
         "    char what[96];",
         "    va_list ap;",
         "    va_start(ap, fmt);",
         "    vsnprintf(what, sizeof what, fmt, ap);",
         "    va_end(ap);",
         "    snprintf(c->err->message, sizeof c->err->message, \"%s: %s: %s at byte %zu of %zu\",",
         "             memtirl_wire_reason_name(r), path, what, at, c->len);",
         "    return r;",
         "}",
         "",
         "static memtirl_wire_reason_t mw_skip(mw_cur_t *c, size_t n, const char *field)",
         "{",
         "    if (n > c->len - c->pos)",
         "        return mw_fail(c, MEMTIRL_WIRE_SHORT, c->pos, field, \"needs %zu bytes, %zu left\", n, c->len - c->pos);",
         "    c->pos += n;",
         "    return MEMTIRL_WIRE_OK;",
         "}",
         "",
         "static int64_t mw_read(const uint8_t *p, int bytes)",
         "{",
         "    uint64_t v = 0;",
         "    for (int i = 0; i < bytes; ++i)",
         "        v = (v << 8) | p[i];",
         "    if (bytes < 8 && (v >> (8 * bytes - 1)) & 1)",
         "        v |= ~(uint64_t)0 << (8 * bytes);",
         "    return (int64_t)v;",
         "}",
         "",
         "/* An integer that sizes later arrays: 0 <= n <= max. */",
         "static memtirl_wire_reason_t mw_size_field(mw_cur_t *c, const char *field, int bytes, long long max, int64_t *n)",
         "{",
         "    size_t at = c->pos;",
         "    memtirl_wire_reason_t r = mw_skip(c, (size_t)bytes, field);",
         "    if (r != MEMTIRL_WIRE_OK)",
         "        return r;",
         "    *n = mw_read(c->p + at, bytes);",
         "    if (*n < 0 || *n > max)",
         "        return mw_fail(c, MEMTIRL_WIRE_SIZE_FIELD, at, field, \"%s = %lld outside 0..%lld\", field, (long long)*n, max);",
         "    if (c->visit)",
         "        c->visit(c->ctx, MEMTIRL_WIRE_FIELD_SIZE, at, bytes, max);",
         "    return MEMTIRL_WIRE_OK;",
         "}",
         "",
         "/* int32 length including the NUL (so 1..max+1), the bytes, a NUL at the end and nowhere else. */",
         "static memtirl_wire_reason_t mw_string(mw_cur_t *c, const char *field, long long max)",
         "{",
         "    size_t at = c->pos;",
         "    memtirl_wire_reason_t r = mw_skip(c, 4, field);",
         "    if (r != MEMTIRL_WIRE_OK)",
         "        return r;",
         "    int64_t n = mw_read(c->p + at, 4);",
         "    if (n < 1 || n > max + 1)",
         "        return mw_fail(c, MEMTIRL_WIRE_STRING, at, field, \"string length %lld outside 1..%lld\", (long long)n, max + 1);",
         "    size_t s = c->pos;",
         "    if ((r = mw_skip(c, (size_t)n, field)) != MEMTIRL_WIRE_OK)",
         "        return r;",
         "    if (c->p[s + (size_t)n - 1] != 0)",
         "        return mw_fail(c, MEMTIRL_WIRE_STRING, s + (size_t)n - 1, field, \"string not NUL-terminated\");",
         "    const void *nul = memchr(c->p + s, 0, (size_t)n - 1);",
         "    if (nul)",
         "        return mw_fail(c, MEMTIRL_WIRE_STRING, (size_t)((const uint8_t *)nul - c->p), field, \"NUL inside the string\");",
         "    if (c->visit)",
         "        c->visit(c->ctx, MEMTIRL_WIRE_FIELD_STRING, at, 4, max);",
         "    return MEMTIRL_WIRE_OK;",
         "}",
         "",
         "/* --- random valid encodings --- */",
         "typedef struct mw_rng { uint64_t s; } mw_rng_t;",
         "",
         "static uint64_t mw_next(mw_rng_t *g)",
         "{",
         "    uint64_t z = (g->s += 0x9e3779b97f4a7c15ULL);",
         "    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;",
         "    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;",
         "    return z ^ (z >> 31);",
         "}",
         "",
         "/* Mostly small, sometimes 0 or the maximum: the edges are where decoders break. */",
         "static int64_t mw_pick(mw_rng_t *g, int64_t max)",
         "{",
         "    uint64_t r = mw_next(g);",
         "    if (r % 8 == 0)",
         "        return max;",
         "    if (r % 8 == 1)",
         "        return 0;",
         "    int64_t small = max < 5 ? max : 5;",
         "    return (int64_t)((r >> 8) % (uint64_t)(small + 1));",
         "}",
         "",
         "static int mw_put(uint8_t *buf, size_t cap, size_t *pos, int64_t v, int bytes)",
         "{",
         "    if ((size_t)bytes > cap - *pos)",
         "        return -1;",
         "    for (int i = 0; i < bytes; ++i)",
         "        buf[*pos + (size_t)i] = (uint8_t)((uint64_t)v >> (8 * (bytes - 1 - i)));",
         "    *pos += (size_t)bytes;",
         "    return 0;",
         "}",
         "",
         "/* Real numbers get an exponent below all-ones, so no NaN whose bits a decoder might change. */",
         "static int mw_put_random(mw_rng_t *g, uint8_t *buf, size_t cap, size_t *pos, int bytes, int real)",
         "{",
         "    size_t at = *pos;",
         "    if (mw_put(buf, cap, pos, (int64_t)mw_next(g), bytes) != 0)",
         "        return -1;",
         "    if (real)",
         "        buf[at] &= 0xbf;",
         "    return 0;",
         "}",
         "",
         "static int mw_put_string(mw_rng_t *g, uint8_t *buf, size_t cap, size_t *pos, int64_t max)",
         "{",
         "    int64_t n = mw_pick(g, max);",
         "    if (mw_put(buf, cap, pos, n + 1, 4) != 0 || (size_t)n + 1 > cap - *pos)",
         "        return -1;",
         "    for (int64_t i = 0; i < n; ++i)",
         "        buf[(*pos)++] = (uint8_t)(' ' + mw_next(g) % 95);",
         "    buf[(*pos)++] = 0;",
         "    return 0;",
         "}",
         "",
         "const char *memtirl_wire_reason_name(memtirl_wire_reason_t reason)",
         "{",
         "    switch (reason) {"]
    for r in REASONS:
        c.append("    case MEMTIRL_WIRE_%s: return \"%s\";" % (r.upper(), r))
    c += ["    }",
          "    return \"unknown\";",
          "}",
          "",
          "void memtirl_wire_count(int64_t *counters, memtirl_wire_reason_t reason)",
          "{",
          "    if (counters && reason > MEMTIRL_WIRE_OK && (int)reason < MEMTIRL_WIRE_NUM_REASONS)",
          "        counters[reason - 1]++;",
          "}",
          ""]
    for st in order:
        emit_walk(st, types, c)
        emit_sample(st, types, c)
    c.append(gen_wire_json.RUNTIME)
    for st in order:
        gen_wire_json.emit_json(st, c)
    for st in structs:
        gen_wire_json.emit_top(st, c)
    for st in structs:
        c += ["static memtirl_wire_reason_t mw_check_%s(const uint8_t *buf, size_t len, memtirl_wire_error_t *err," % st.name,
              "                                           memtirl_wire_visit_fn visit, void *ctx)",
              "{",
              "    mw_cur_t c;",
              "    memset(&c, 0, sizeof c);",
              "    c.p = buf;",
              "    c.len = buf ? len : 0;",
              "    c.type = \"%s\";" % st.name,
              "    c.err = err;",
              "    c.visit = visit;",
              "    c.ctx = ctx;",
              "    if (err) {",
              "        err->reason = MEMTIRL_WIRE_OK;",
              "        err->offset = 0;",
              "        err->message[0] = 0;",
              "        err->empty_byte_array = NULL;",
              "    }",
              "    if (c.len < 8)",
              "        return mw_fail(&c, MEMTIRL_WIRE_SHORT, 0, NULL, \"%zu bytes, no fingerprint\", c.len);",
              "    if (mw_read(c.p, 8) != MEMTIRL_WIRE_FINGERPRINT_%s)" % st.name,
              "        return mw_fail(&c, MEMTIRL_WIRE_FINGERPRINT, 0, NULL, \"fingerprint %016llx is not %016llx\",",
              "                       (unsigned long long)mw_read(c.p, 8), (unsigned long long)MEMTIRL_WIRE_FINGERPRINT_%s);" % st.name,
              "    /* Far beyond any encoding (not a message with a few stray bytes): refused unread. */",
              "    if (c.len > 2 * MEMTIRL_WIRE_MAX_SIZE_%s)" % st.name,
              "        return mw_fail(&c, MEMTIRL_WIRE_OVERSIZE, 0, NULL, \"%%zu bytes, over twice the largest valid encoding (%%zu)\", c.len, MEMTIRL_WIRE_MAX_SIZE_%s);" % st.name,
              "    c.pos = 8;",
              "    memtirl_wire_reason_t r = mw_walk_%s(&c);" % st.name,
              "    if (r != MEMTIRL_WIRE_OK)",
              "        return r;",
              "    if (c.pos != c.len)",
              "        return mw_fail(&c, MEMTIRL_WIRE_TRAILING, c.pos, NULL, \"%zu bytes after the last field\", c.len - c.pos);",
              "    if (err)",
              "        err->empty_byte_array = c.empty_bytes;",
              "    return MEMTIRL_WIRE_OK;",
              "}",
              "",
              "memtirl_wire_reason_t memtirl_wire_check_%s(const uint8_t *buf, size_t len, memtirl_wire_error_t *err)" % st.name,
              "{",
              "    return mw_check_%s(buf, len, err, NULL, NULL);" % st.name,
              "}",
              "",
              "static size_t mw_sample_top_%s(uint8_t *buf, size_t cap, uint64_t seed)" % st.name,
              "{",
              "    mw_rng_t g = {seed};",
              "    size_t pos = 0;",
              "    if (mw_put(buf, cap, &pos, MEMTIRL_WIRE_FINGERPRINT_%s, 8) != 0 || mw_sample_%s(&g, buf, cap, &pos) != 0)" % (st.name, st.name),
              "        return 0;",
              "    return pos;",
              "}",
              ""]
    c.append("const memtirl_wire_type_t memtirl_wire_types[] = {")
    for st in structs:
        full = "%s.%s" % (st.package, st.name) if st.package else st.name
        c.append("    {\"%s\", memtirl_wire_check_%s, MEMTIRL_WIRE_FINGERPRINT_%s, MEMTIRL_WIRE_MAX_SIZE_%s, mw_check_%s, mw_sample_top_%s, mw_json_top_%s}," % (full, st.name, st.name, st.name, st.name, st.name, st.name))
    c += ["};",
          "const size_t memtirl_wire_num_types = sizeof memtirl_wire_types / sizeof memtirl_wire_types[0];",
          "",
          "const memtirl_wire_type_t *memtirl_wire_type_by_fingerprint(int64_t fingerprint)",
          "{",
          "    for (size_t i = 0; i < memtirl_wire_num_types; ++i)",
          "        if (memtirl_wire_types[i].fingerprint == fingerprint)",
          "            return &memtirl_wire_types[i];",
          "    return NULL;",
          "}",
          "",
          "const memtirl_wire_type_t *memtirl_wire_type_by_name(const char *name)",
          "{",
          "    if (!name)",
          "        return NULL;",
          "    for (size_t i = 0; i < memtirl_wire_num_types; ++i) {",
          "        const char *full = memtirl_wire_types[i].name;",
          "        const char *dot = strrchr(full, '.');",
          "        if (strcmp(full, name) == 0 || (dot && strcmp(dot + 1, name) == 0))",
          "            return &memtirl_wire_types[i];",
          "    }",
          "    return NULL;",
          "}",
          ""]
    return "\n".join(h) + "\n", "\n".join(c)


def write_if_changed(path, text):
    try:
        if open(path, encoding="utf-8").read() == text:
            return
    except OSError:
        pass
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--header", required=True)
    ap.add_argument("--source", required=True)
    ap.add_argument("--print-fingerprints", action="store_true",
                    help="also print each type's fingerprint")
    ap.add_argument("lcm", nargs="+")
    a = ap.parse_args()
    try:
        structs = []
        for path in a.lcm:
            structs += parse_file(path)
        if not structs:
            raise GenError("no struct in %s" % " ".join(a.lcm))
        types, order = analyse(structs)
        header, source = generate(structs, types, order)
    except (GenError, OSError) as e:
        print("gen_wire_checks.py: error: %s" % e, file=sys.stderr)
        return 1
    write_if_changed(a.header, header)
    write_if_changed(a.source, source)
    if a.print_fingerprints:
        for st in structs:
            print("%s 0x%016x %d" % (st.name, st.fingerprint, st.max_body + 8))
    return 0


if __name__ == "__main__":
    sys.exit(main())
