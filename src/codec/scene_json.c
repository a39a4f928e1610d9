/*
 * scene_json.c — scene JSON ⇄ arch_scene, --set style overrides, error objects.
 *
 * DESIGN. The engine's field table (arch_scene_fields) is the only list of scalar fields: a key
 * "S" inside "params" is the field whose path is "params.S". Decoding starts from the defaults,
 * checks the JSON type of every given key here (the engine sees only doubles, size_t and ints)
 * and leaves ranges and cross-field rules to arch_scene_validate, except where a value cannot
 * even be stored (a negative count). The "initial" section holds the user-supplied arrays.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "codec_int.h"

#define PATH_MAX_LEN 128

static const char *const scalar_sections[] = {"params", "effects", "numerics", "run", "units",
                                                NULL};
static const char *const initial_keys[] = {"theta", "m", "x0", "parent", NULL};

void codec_global_init(void)
{
    json_object_seed(0);
}

/* Field whose path is section.key, or NULL. */
static const arch_field *find_field(const char *section, const char *key)
{
    size_t n, len = strlen(section);
    const arch_field *f = arch_scene_fields(&n);
    for (size_t i = 0; i < n; ++i)
        if (strncmp(f[i].path, section, len) == 0 && f[i].path[len] == '.' &&
            strcmp(f[i].path + len + 1, key) == 0)
            return &f[i];
    return NULL;
}

static int is_scalar_section(const char *name)
{
    for (size_t i = 0; scalar_sections[i]; ++i)
        if (strcmp(scalar_sections[i], name) == 0)
            return 1;
    return 0;
}

/* "a, b, c": the keys allowed in a section, or the section names at the root (section NULL). */
static void allowed_keys(char *out, size_t cap, const char *section)
{
    codec_buf b;
    codec_buf_init(&b, NULL, NULL);
    if (!section) {
        for (size_t i = 0; scalar_sections[i]; ++i) {
            codec_buf_puts(&b, scalar_sections[i]);
            codec_buf_puts(&b, ", ");
        }
        codec_buf_puts(&b, "initial");
    } else if (strcmp(section, "initial") == 0) {
        for (size_t i = 0; initial_keys[i]; ++i) {
            codec_buf_puts(&b, i ? ", " : "");
            codec_buf_puts(&b, initial_keys[i]);
        }
    } else {
        size_t n, len = strlen(section);
        const arch_field *f = arch_scene_fields(&n);
        int first = 1;
        for (size_t i = 0; i < n; ++i) {
            if (strncmp(f[i].path, section, len) != 0 || f[i].path[len] != '.')
                continue;
            codec_buf_puts(&b, first ? "" : ", ");
            codec_buf_puts(&b, f[i].path + len + 1);
            first = 0;
        }
    }
    snprintf(out, cap, "%s", b.status == ARCH_OK && b.data ? b.data : "");
    codec_buf_fini(&b);
}

static arch_status fail_unknown(arch_error *err, const char *path, const char *section)
{
    char allowed[300];
    allowed_keys(allowed, sizeof allowed, section);
    return arch_error_set(err, ARCH_EINVAL, path, "%s: unknown %s; allowed: %s", path,
                          section ? "key" : "section", allowed);
}

/* "\"a\", \"b\"": the names of an enum field. */
static void enum_names(char *out, size_t cap, const arch_field *f)
{
    size_t used = 0;
    out[0] = '\0';
    for (size_t i = 0; f->names[i] && used < cap; ++i) {
        int w = snprintf(out + used, cap - used, "%s\"%s\"", i ? ", " : "", f->names[i]);
        if (w < 0)
            break;
        used += (size_t)w;
    }
}

static arch_status decode_count(const arch_field *f, const json_t *v, const char *path,
                                size_t *out, arch_error *err)
{
    double d;
    if (json_is_integer(v)) {
        d = (double)json_integer_value(v);
    } else if (json_is_real(v)) {
        d = json_real_value(v);
        if (d != floor(d))
            return arch_error_set(err, ARCH_EINVAL, path, "%s must be an integer (got %.17g)", path,
                                  d);
    } else {
        return arch_error_set(err, ARCH_EINVAL, path, "%s must be an integer (got %s)", path,
                              codec_json_type_name(v));
    }
    /* A value outside the table's range could not be stored in a size_t faithfully; say the
     * same as arch_scene_validate would. */
    if (d < f->min || d > f->max)
        return arch_error_set(err, ARCH_EINVAL, path, "%s must be an integer in [%g, %g]", path,
                              f->min, f->max);
    *out = (size_t)d;
    return ARCH_OK;
}

static arch_status decode_enum(const arch_field *f, const json_t *v, const char *path, int *out,
                               arch_error *err)
{
    char names[256];
    enum_names(names, sizeof names, f);
    if (!json_is_string(v))
        return arch_error_set(err, ARCH_EINVAL, path, "%s must be a string, one of %s (got %s)",
                              path, names, codec_json_type_name(v));
    const char *s = json_string_value(v);
    for (int i = 0; f->names[i]; ++i) {
        if (strcmp(f->names[i], s) == 0) {
            *out = i;
            return ARCH_OK;
        }
    }
    return arch_error_set(err, ARCH_EINVAL, path, "%s must be one of %s (got \"%.64s\")", path,
                          names, s);
}

static arch_status decode_scalar(const arch_field *f, const json_t *v, const char *path,
                                 arch_scene *sc, arch_error *err)
{
    char *p = (char *)sc + f->offset;
    switch (f->type) {
    case ARCH_FIELD_REAL:
        if (!json_is_number(v))
            return arch_error_set(err, ARCH_EINVAL, path, "%s must be a number (got %s)", path,
                                  codec_json_type_name(v));
        *(double *)p = json_number_value(v);
        return ARCH_OK;
    case ARCH_FIELD_COUNT:
        return decode_count(f, v, path, (size_t *)p, err);
    case ARCH_FIELD_ENUM:
        return decode_enum(f, v, path, (int *)p, err);
    case ARCH_FIELD_BOOL:
        if (!json_is_boolean(v))
            return arch_error_set(err, ARCH_EINVAL, path, "%s must be true or false (got %s)", path,
                                  codec_json_type_name(v));
        *(int *)p = json_is_true(v) ? 1 : 0;
        return ARCH_OK;
    }
    return arch_error_set(err, ARCH_EINTERNAL, path, "%s: unknown field type", path);
}

static arch_status decode_section(const char *name, const json_t *obj, arch_scene *sc,
                                  arch_error *err)
{
    char path[PATH_MAX_LEN];
    if (!json_is_object(obj))
        return arch_error_set(err, ARCH_EINVAL, name, "%s must be an object (got %s)", name,
                              codec_json_type_name(obj));
    const char *key;
    json_t *v;
    json_object_foreach((json_t *)obj, key, v) {
        codec_path_key(path, sizeof path, name, key);
        const arch_field *f = find_field(name, key);
        if (!f)
            return fail_unknown(err, path, name);
        arch_status rc = decode_scalar(f, v, path, sc, err);
        if (rc != ARCH_OK)
            return rc;
    }
    return ARCH_OK;
}

/* A non-empty array of numbers (exactly `want` of them when want > 0) into a new array. */
static arch_status decode_numbers(const json_t *v, const char *path, size_t want, double **out,
                                  size_t *n_out, arch_error *err)
{
    size_t n = json_array_size(v);
    if (!json_is_array(v) || n == 0 || (want && n != want)) {
        char got[48];
        if (json_is_array(v))
            snprintf(got, sizeof got, "an array of length %zu", n);
        else
            snprintf(got, sizeof got, "%s", codec_json_type_name(v));
        if (want)
            return arch_error_set(err, ARCH_EINVAL, path,
                                  "%s must be an array of %zu numbers (got %s)", path, want, got);
        return arch_error_set(err, ARCH_EINVAL, path,
                              "%s must be a non-empty array of numbers (got %s)", path, got);
    }
    double *a = malloc(n * sizeof *a);
    if (!a)
        return arch_error_set(err, ARCH_ENOMEM, path, "%s: out of memory", path);
    arch_status rc = codec_get_reals(v, path, 0, a, n, err);
    if (rc != ARCH_OK) {
        free(a);
        return rc;
    }
    *out = a;
    *n_out = n;
    return ARCH_OK;
}

static arch_status decode_initial(const json_t *obj, arch_scene *sc, arch_error *err)
{
    char path[PATH_MAX_LEN];
    if (!json_is_object(obj))
        return arch_error_set(err, ARCH_EINVAL, "initial", "initial must be an object (got %s)",
                              codec_json_type_name(obj));
    const char *key;
    json_t *v;
    json_object_foreach((json_t *)obj, key, v) {
        codec_path_key(path, sizeof path, "initial", key);
        arch_status rc;
        if (strcmp(key, "theta") == 0) {
            rc = decode_numbers(v, path, 0, &sc->initial.theta, &sc->initial.n_theta, err);
        } else if (strcmp(key, "m") == 0) {
            rc = decode_numbers(v, path, 0, &sc->initial.m, &sc->initial.n_m, err);
        } else if (strcmp(key, "x0") == 0) {
            double *x0 = NULL;
            size_t n = 0;
            rc = decode_numbers(v, path, 2, &x0, &n, err);
            if (rc == ARCH_OK) {
                sc->initial.x0[0] = x0[0];
                sc->initial.x0[1] = x0[1];
            }
            free(x0);
        } else if (strcmp(key, "parent") == 0) {
            const char *text = json_string_value(v);
            if (!text || strlen(text) >= sizeof sc->initial.parent)
                return arch_error_set(
                    err, ARCH_EINVAL, path,
                    "%s must be a cache key: a string of 64 lower-case hex digits", path);
            snprintf(sc->initial.parent, sizeof sc->initial.parent, "%s", text);
            rc = ARCH_OK;
        } else {
            rc = fail_unknown(err, path, "initial");
        }
        if (rc != ARCH_OK)
            return rc;
    }
    return ARCH_OK;
}

/* numerics.accuracy (docs/accuracy.md): a named preset given in the scene fixes Q, head_nf,
 * head_nq, rtol and atol; any of them also given with a different value is an error naming that
 * field. Without an explicit preset, the fields decoded as given and the label follows them
 * (arch_accuracy_of: "custom" as soon as one differs from the default preset). */
static arch_status resolve_accuracy(const json_t *root, arch_scene *sc, arch_error *err)
{
    const json_t *num = json_object_get(root, "numerics");
    const json_t *acc = num ? json_object_get(num, "accuracy") : NULL;
    if (!acc || sc->numerics.accuracy == ARCH_ACCURACY_CUSTOM) {
        if (!acc)
            sc->numerics.accuracy = arch_accuracy_of(sc);
        return ARCH_OK;
    }
    arch_scene preset = *sc;
    arch_accuracy_apply(&preset, sc->numerics.accuracy);
    const char *key;
    json_t *v;
    json_object_foreach((json_t *)num, key, v) {
        char path[PATH_MAX_LEN];
        codec_path_key(path, sizeof path, "numerics", key);
        if (!arch_accuracy_controls(path))
            continue;
        const arch_field *f = find_field("numerics", key);
        const char *a = (const char *)sc + f->offset, *b = (const char *)&preset + f->offset;
        const int differs = f->type == ARCH_FIELD_REAL ? *(const double *)a != *(const double *)b
                                                       : *(const size_t *)a != *(const size_t *)b;
        if (differs)
            return arch_error_set(
                err, ARCH_EINVAL, path,
                "%s conflicts with numerics.accuracy = \"%s\", which fixes it; drop "
                "one of them, or use numerics.accuracy = \"custom\"",
                path, json_string_value(acc));
    }
    arch_accuracy_apply(sc, sc->numerics.accuracy);
    return ARCH_OK;
}

arch_status codec_scene_from_json(const json_t *root, arch_scene *sc, arch_error *err)
{
    char path[PATH_MAX_LEN];
    arch_status rc = ARCH_OK;
    arch_scene_init(sc);
    if (!json_is_object(root)) {
        rc = arch_error_set(err, ARCH_EINVAL, "", "a scene must be a JSON object (got %s)",
                            root ? codec_json_type_name(root) : "nothing");
        goto done;
    }
    const char *key;
    json_t *v;
    json_object_foreach((json_t *)root, key, v) {
        codec_path_key(path, sizeof path, "", key);
        if (is_scalar_section(key))
            rc = decode_section(key, v, sc, err);
        else if (strcmp(key, "initial") == 0)
            rc = decode_initial(v, sc, err);
        else
            rc = fail_unknown(err, path, NULL);
        if (rc != ARCH_OK)
            goto done;
    }
    if ((rc = resolve_accuracy(root, sc, err)) != ARCH_OK)
        goto done;
    rc = arch_scene_validate(sc, err);
done:
    if (rc != ARCH_OK)
        arch_scene_fini(sc);
    return rc;
}

json_t *codec_json_parse(const char *text, size_t len, arch_error *err)
{
    json_error_t jerr;
    json_t *root = json_loadb(text, len, JSON_REJECT_DUPLICATES, &jerr);
    if (root)
        return root;
    const char *what = "invalid JSON";
    switch (json_error_code(&jerr)) {
    case json_error_duplicate_key: what = "duplicate key"; break;
    case json_error_invalid_utf8: what = "invalid UTF-8"; break;
    case json_error_out_of_memory:
        arch_error_set(err, ARCH_ENOMEM, "", "out of memory while parsing JSON");
        return NULL;
    default: break;
    }
    arch_error_set(err, ARCH_EINVAL, "", "%s at line %d, column %d: %s", what, jerr.line,
                   jerr.column, jerr.text);
    return NULL;
}

arch_status codec_scene_from_text(const char *text, size_t len, arch_scene *sc, arch_error *err)
{
    json_t *root = codec_json_parse(text, len, err);
    if (!root) {
        arch_scene_init(sc);
        return err ? err->code : ARCH_EINVAL;
    }
    arch_status rc = codec_scene_from_json(root, sc, err);
    json_decref(root);
    return rc;
}

/* ---------------------------------------------------------------------------------------------
 * Encoding.
 * ------------------------------------------------------------------------------------------- */
static json_t *real_or_null(double v)
{
    return isfinite(v) ? json_real(v) : json_null();
}

static json_t *reals_array(const double *v, size_t n)
{
    json_t *a = json_array();
    for (size_t i = 0; a && i < n; ++i) {
        if (json_array_append_new(a, real_or_null(v[i])) != 0) {
            json_decref(a);
            a = NULL;
        }
    }
    return a;
}

static json_t *scalar_to_json(const arch_scene *sc, const arch_field *f)
{
    const char *p = (const char *)sc + f->offset;
    if (strcmp(f->path, "numerics.accuracy") == 0) /* the effective label, never a stale one */
        return json_string(f->names[arch_accuracy_of(sc)]);
    switch (f->type) {
    case ARCH_FIELD_REAL:
        return real_or_null(*(const double *)p);
    case ARCH_FIELD_COUNT:
        return json_integer((json_int_t) * (const size_t *)p);
    case ARCH_FIELD_ENUM: {
        int v = *(const int *)p, n = 0;
        while (f->names[n])
            ++n;
        return v >= 0 && v < n ? json_string(f->names[v]) : json_integer(v);
    }
    case ARCH_FIELD_BOOL:
        return json_boolean(*(const int *)p);
    }
    return NULL;
}

static int initial_present(const arch_scene *sc)
{
    return sc->initial.theta || sc->initial.m || sc->initial.x0[0] != 0.0 ||
           sc->initial.x0[1] != 0.0 || sc->initial.parent[0];
}

/* {"theta": [...], "m": [...], "x0": [x, y]} with the arrays that are present. */
static json_t *initial_to_json(const arch_scene *sc)
{
    json_t *o = json_object();
    if (!o)
        return NULL;
    int bad = 0;
    if (sc->initial.theta)
        bad |= json_object_set_new(o, "theta", reals_array(sc->initial.theta, sc->initial.n_theta));
    if (sc->initial.m)
        bad |= json_object_set_new(o, "m", reals_array(sc->initial.m, sc->initial.n_m));
    bad |= json_object_set_new(o, "x0", reals_array(sc->initial.x0, 2));
    if (sc->initial.parent[0]) /* only for a continuation: other texts keep their keys */
        bad |= json_object_set_new(o, "parent", json_string(sc->initial.parent));
    if (bad) {
        json_decref(o);
        return NULL;
    }
    return o;
}

json_t *codec_scene_to_json(const arch_scene *sc)
{
    if (!sc)
        return NULL;
    json_t *root = json_object();
    if (!root)
        return NULL;
    size_t n;
    const arch_field *f = arch_scene_fields(&n);
    for (size_t i = 0; i < n; ++i) {
        const char *dot = strchr(f[i].path, '.');
        char section[32];
        snprintf(section, sizeof section, "%.*s", (int)(dot - f[i].path), f[i].path);
        json_t *obj = json_object_get(root, section);
        if (!obj && json_object_set_new(root, section, obj = json_object()) != 0)
            goto fail;
        if (json_object_set_new(obj, dot + 1, scalar_to_json(sc, &f[i])) != 0)
            goto fail;
    }
    if (initial_present(sc) && json_object_set_new(root, "initial", initial_to_json(sc)) != 0)
        goto fail;
    return root;
fail:
    json_decref(root);
    return NULL;
}

const char *codec_field_type_name(arch_field_type t)
{
    switch (t) {
    case ARCH_FIELD_REAL: return "real";
    case ARCH_FIELD_COUNT: return "count";
    case ARCH_FIELD_ENUM: return "enum";
    case ARCH_FIELD_BOOL: return "bool";
    }
    return "?";
}

/* One field's entry of codec_fields_json; def is the default scene. */
static json_t *field_to_json(const arch_field *f, const arch_scene *def)
{
    json_t *o = json_pack("{s:s,s:s,s:o,s:s,s:s}", "path", f->path, "type",
                          codec_field_type_name(f->type), "default", scalar_to_json(def, f),
                          "unit", f->unit, "doc", f->doc);
    int bad = o == NULL;
    if (!bad && f->type == ARCH_FIELD_REAL)
        bad = json_object_set_new(o, "min", real_or_null(f->min)) != 0 ||
              json_object_set_new(o, "max", real_or_null(f->max)) != 0 ||
              json_object_set_new(o, "min_open", json_boolean(f->min_open)) != 0;
    else if (!bad && f->type == ARCH_FIELD_COUNT)
        bad = json_object_set_new(o, "min", json_integer((json_int_t)f->min)) != 0 ||
              json_object_set_new(o, "max", json_integer((json_int_t)f->max)) != 0 ||
              json_object_set_new(o, "min_open", json_boolean(f->min_open)) != 0;
    else if (!bad && f->type == ARCH_FIELD_ENUM) {
        json_t *values = json_array();
        bad = json_object_set_new(o, "values", values) != 0;
        for (size_t k = 0; !bad && f->names[k]; ++k)
            bad = json_array_append_new(values, json_string(f->names[k])) != 0;
    }
    if (bad) {
        json_decref(o);
        return NULL;
    }
    return o;
}

json_t *codec_fields_json(void)
{
    arch_scene def;
    arch_scene_init(&def);
    size_t n;
    const arch_field *f = arch_scene_fields(&n);
    json_t *arr = json_array();
    json_t *root = json_pack("{s:o}", "fields", arr);
    int bad = root == NULL;
    for (size_t i = 0; !bad && i < n; ++i)
        bad = json_array_append_new(arr, field_to_json(&f[i], &def)) != 0;
    arch_scene_fini(&def);
    if (bad) {
        json_decref(root);
        return NULL;
    }
    return root;
}

/* ---------------------------------------------------------------------------------------------
 * Overrides.
 * ------------------------------------------------------------------------------------------- */
arch_status codec_scene_override(json_t *root, const char *assignment, arch_error *err)
{
    char section[PATH_MAX_LEN], path[PATH_MAX_LEN];
    const char *eq = assignment ? strchr(assignment, '=') : NULL;
    if (!eq || eq == assignment)
        return arch_error_set(err, ARCH_EINVAL, "",
                              "expected path=value, e.g. params.kappa_c=2.5 (got \"%.200s\")",
                              assignment ? assignment : "");
    snprintf(path, sizeof path, "%.*s", (int)(eq - assignment), assignment);
    const char *dot = strchr(path, '.');
    if (!dot)
        return fail_unknown(err, path, NULL);
    snprintf(section, sizeof section, "%.*s", (int)(dot - path), path);
    const char *key = dot + 1;
    const arch_field *f = NULL;
    if (is_scalar_section(section)) {
        f = find_field(section, key);
        if (!f)
            return fail_unknown(err, path, section);
    } else if (strcmp(section, "initial") == 0) {
        int known = 0;
        for (size_t i = 0; initial_keys[i]; ++i)
            known |= strcmp(initial_keys[i], key) == 0;
        if (!known)
            return fail_unknown(err, path, section);
    } else {
        return fail_unknown(err, section, NULL);
    }
    if (!json_is_object(root))
        return arch_error_set(err, ARCH_EINVAL, "", "a scene must be a JSON object (got %s)",
                              root ? codec_json_type_name(root) : "nothing");

    const char *text = eq + 1;
    json_t *value;
    if (f && f->type == ARCH_FIELD_ENUM && text[0] != '"') {
        value = json_string(text);
        if (!value)
            return arch_error_set(err, ARCH_EINVAL, path, "%s: the value must be valid UTF-8",
                                  path);
    } else {
        json_error_t jerr;
        value = json_loads(text, JSON_DECODE_ANY | JSON_REJECT_DUPLICATES, &jerr);
        if (!value)
            return arch_error_set(err, ARCH_EINVAL, path, "%s: value \"%.100s\" is not JSON (%s)",
                                  path, text, jerr.text);
    }
    json_t *obj = json_object_get(root, section);
    if (!obj) {
        obj = json_object();
        if (!obj || json_object_set_new(root, section, obj) != 0) {
            json_decref(value);
            return arch_error_set(err, ARCH_ENOMEM, path, "%s: out of memory", path);
        }
    } else if (!json_is_object(obj)) {
        json_decref(value);
        return arch_error_set(err, ARCH_EINVAL, section, "%s must be an object (got %s)", section,
                              codec_json_type_name(obj));
    }
    if (json_object_set_new(obj, key, value) != 0)
        return arch_error_set(err, ARCH_ENOMEM, path, "%s: out of memory", path);
    return ARCH_OK;
}

/* ---------------------------------------------------------------------------------------------
 * Error objects.
 * ------------------------------------------------------------------------------------------- */
json_t *codec_error_to_json(const arch_error *err)
{
    arch_error internal;
    if (!err) {
        arch_error_clear(&internal);
        internal.code = ARCH_EINTERNAL;
        snprintf(internal.message, sizeof internal.message, "%s", arch_strerror(ARCH_EINTERNAL));
        err = &internal;
    }
    return json_pack("{s:s, s:s, s:o, s:o, s:i}", "code", arch_status_name(err->code), "message",
                     err->message[0] ? err->message : arch_strerror(err->code), "field",
                     err->field[0] ? json_string(err->field) : json_null(), "t", real_or_null(err->t),
                     "foreign", err->foreign);
}

arch_status codec_error_from_json(const json_t *obj, arch_error *err)
{
    const char *code = NULL, *message = NULL;
    json_t *field = NULL, *t = NULL;
    int foreign = 0;
    json_error_t jerr;
    arch_error_clear(err);
    if (json_unpack_ex((json_t *)obj, &jerr, 0, "{s:s, s:s, s?o, s?o, s?i}", "code", &code,
                       "message", &message, "field", &field, "t", &t, "foreign", &foreign) != 0)
        return arch_error_set(err, ARCH_EINVAL, "", "malformed error object: %s", jerr.text);
    int found = 0;
    for (int c = 0; c < ARCH_STATUS_COUNT; ++c) {
        if (strcmp(arch_status_name((arch_status)c), code) == 0) {
            err->code = (arch_status)c;
            found = 1;
        }
    }
    if (!found)
        return arch_error_set(err, ARCH_EINVAL, "code", "code: unknown status \"%.64s\"", code);
    if (field && !json_is_null(field) && !json_is_string(field))
        return arch_error_set(err, ARCH_EINVAL, "field", "field must be a string or null (got %s)",
                              codec_json_type_name(field));
    if (t && !json_is_null(t) && !json_is_number(t))
        return arch_error_set(err, ARCH_EINVAL, "t", "t must be a number or null (got %s)",
                              codec_json_type_name(t));
    err->foreign = foreign;
    err->t = t && json_is_number(t) ? json_number_value(t) : NAN;
    snprintf(err->message, sizeof err->message, "%s", message);
    snprintf(err->field, sizeof err->field, "%s", field && json_is_string(field) ? json_string_value(field) : "");
    return ARCH_OK;
}
