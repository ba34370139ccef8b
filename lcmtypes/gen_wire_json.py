"""JSON writers for gen_wire_checks.py: one C function per struct that prints a
checked encoding as a JSON object (field names as in the .lcm file, arrays as
nested JSON arrays). They run only on a buffer the generated check accepted, so
they read without bounds tests of their own; memtirl-log-decode --dump uses
them so a dump shows exactly what a receiver would accept."""

PRIM_FMT = {
    "int8_t": 1, "int16_t": 2, "int32_t": 4, "int64_t": 8, "byte": 1, "boolean": 1,
}

RUNTIME = r"""
/* --- JSON writers (lcmtypes/gen_wire_json.py) --- */
typedef struct mw_json { const uint8_t *p; size_t pos; FILE *f; } mw_json_t;

/* A set of .lcm files without floats or strings leaves some helpers unused. */
#if defined(__GNUC__)
#define MW_JSON_HELPER static __attribute__((unused))
#else
#define MW_JSON_HELPER static
#endif

MW_JSON_HELPER int64_t mw_json_int(mw_json_t *j, int bytes)
{
    int64_t v = mw_read(j->p + j->pos, bytes);
    j->pos += (size_t)bytes;
    return v;
}

MW_JSON_HELPER void mw_json_real(mw_json_t *j, int bytes)
{
    uint64_t u = (uint64_t)mw_read(j->p + j->pos, bytes);
    j->pos += (size_t)bytes;
    double d;
    if (bytes == 4) {
        uint32_t w = (uint32_t)u;
        float x;
        memcpy(&x, &w, sizeof x);
        d = x;
    } else {
        memcpy(&d, &u, sizeof d);
    }
    /* JSON has no NaN or infinity: null keeps the line parseable. */
    if (d != d || d - d != 0)
        fputs("null", j->f);
    else
        fprintf(j->f, bytes == 4 ? "%.9g" : "%.17g", d);
}

MW_JSON_HELPER void mw_json_string(mw_json_t *j)
{
    size_t n = (size_t)mw_read(j->p + j->pos, 4);
    const uint8_t *s = j->p + j->pos + 4;
    j->pos += 4 + n;
    fputc('"', j->f);
    for (size_t i = 0; i + 1 < n; ++i) {
        uint8_t ch = s[i];
        if (ch == '"' || ch == '\\')
            fprintf(j->f, "\\%c", ch);
        else if (ch < 0x20)
            fprintf(j->f, "\\u%04x", ch);
        else
            fputc(ch, j->f);
    }
    fputc('"', j->f);
}
"""


def _value(mem, out, ind):
    t = mem.type
    if t in PRIM_FMT:
        if t == "boolean":
            fn = "fputs(mw_json_int(j, 1) ? \"true\" : \"false\", j->f);"
        elif t == "byte":  # LCM bytes are unsigned (uint8_t in C)
            fn = "fprintf(j->f, \"%u\", (unsigned)(uint8_t)mw_json_int(j, 1));"
        else:
            fn = "fprintf(j->f, \"%%lld\", (long long)mw_json_int(j, %d));" % PRIM_FMT[t]
        out.append(ind + fn)
    elif t in ("float", "double"):
        out.append(ind + "mw_json_real(j, %d);" % (4 if t == "float" else 8))
    elif t == "string":
        out.append(ind + "mw_json_string(j);")
    else:
        out.append(ind + "mw_json_%s(j);" % t)


def emit_json(st, out):
    out.append("static void mw_json_%s(mw_json_t *j)" % st.name)
    out.append("{")
    for f in sorted(st.size_max):
        out.append("    int64_t n_%s = 0;" % f)
    out.append("    fputc('{', j->f);")
    for k, mem in enumerate(st.members):
        out.append("    fputs(\"%s\\\"%s\\\":\", j->f);" % ("," if k else "", mem.name))
        if mem.name in st.size_max:
            out.append("    n_%s = mw_read(j->p + j->pos, %d);" % (mem.name, PRIM_FMT[mem.type]))
        ind = "    "
        for d, (mode, size) in enumerate(mem.dims):
            bound = "(int64_t)%s" % size if mode == 0 else "n_%s" % size
            out.append(ind + "fputc('[', j->f);")
            out.append(ind + "for (int64_t i%d = 0; i%d < %s; ++i%d) {" % (d, d, bound, d))
            ind += "    "
            out.append(ind + "if (i%d) fputc(',', j->f);" % d)
        _value(mem, out, ind)
        for d in reversed(range(len(mem.dims))):
            ind = ind[:-4]
            out.append(ind + "}")
            out.append(ind + "fputc(']', j->f);")
    out.append("    fputc('}', j->f);")
    out.append("}")
    out.append("")


def emit_top(st, out):
    out += ["static void mw_json_top_%s(const uint8_t *buf, FILE *f)" % st.name,
            "{",
            "    mw_json_t j = {buf, 8, f};",
            "    mw_json_%s(&j);" % st.name,
            "}",
            ""]


HEADER_DECL = [
    "/** Prints a buffer the type's check accepted as one JSON object (no newline).",
    " *  Calling it on a buffer the check refused is undefined. */",
    "typedef void (*memtirl_wire_json_fn)(const uint8_t *buf, FILE *f);",
]
