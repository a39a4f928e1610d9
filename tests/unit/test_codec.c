/*
 * test_codec.c — unit tests of src/codec: scene decoding (defaults, every error class with its
 * exact JSON path), canonical text, cache key, overrides, number formatting, result JSON round
 * trip with non-finite values, error objects; and the default scene's cache key pinned as a
 * golden value (test_golden_key), so an accidental change of the canonical text or of the key
 * recipe fails here instead of silently orphaning every cached result.
 */
#define _POSIX_C_SOURCE 200809L

#include <float.h>
#include <math.h>
#include <nettle/sha2.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "check.h"
#include "codec.h"
#include "codec_int.h"

/* ---------------------------------------------------------------------------------------------
 * Helpers.
 * ------------------------------------------------------------------------------------------- */
static arch_status decode(const char *text, arch_scene *sc, arch_error *err)
{
    arch_error_clear(err);
    return codec_scene_from_text(text, strlen(text), sc, err);
}

static char *canonical_of(const char *text)
{
    arch_scene sc;
    arch_error err;
    if (decode(text, &sc, &err) != ARCH_OK) {
        fprintf(stderr, "unexpected decode failure of %s: %s: %s\n", text, err.field, err.message);
        return NULL;
    }
    char *c = codec_scene_canonical(&sc);
    arch_scene_fini(&sc);
    return c;
}

static int scalars_equal(const arch_scene *a, const arch_scene *b)
{
    size_t n;
    const arch_field *f = arch_scene_fields(&n);
    for (size_t i = 0; i < n; ++i) {
        const char *pa = (const char *)a + f[i].offset, *pb = (const char *)b + f[i].offset;
        size_t sz = f[i].type == ARCH_FIELD_REAL    ? sizeof(double)
                    : f[i].type == ARCH_FIELD_COUNT ? sizeof(size_t)
                                                    : sizeof(int);
        if (memcmp(pa, pb, sz) != 0) {
            fprintf(stderr, "field %s differs\n", f[i].path);
            return 0;
        }
    }
    return 1;
}

/* The definition codec_format_real must meet, written the slow way: integers as integers, else
 * the first %.{p}g, p = 1..17, that reads back, with the exponent tidied. */
static void reference_format(double v, char out[64])
{
    if (!isfinite(v)) {
        strcpy(out, "null");
        return;
    }
    if (v == 0.0) {
        strcpy(out, "0");
        return;
    }
    if (fabs(v) < 1e16 && v == floor(v)) {
        snprintf(out, 64, "%.0f", v);
        return;
    }
    for (int p = 1; p <= 17; ++p) {
        snprintf(out, 64, "%.*g", p, v);
        if (strtod(out, NULL) == v)
            break;
    }
    char *e = strchr(out, 'e');
    if (e) {
        int x = atoi(e + 1);
        snprintf(e, 16, "e%d", x);
    }
}

/* ---------------------------------------------------------------------------------------------
 * Number formatting.
 * ------------------------------------------------------------------------------------------- */
static void test_format_real(void)
{
    char b[CODEC_REAL_MAX];
    struct {
        double v;
        const char *text;
    } cases[] = {
        {0.1, "0.1"},          {1.5, "1.5"},        {900.0, "900"},        {-0.0, "0"},
        {0.0, "0"},            {1e-6, "1e-6"},      {2.5e20, "2.5e20"},    {1e16, "1e16"},
        {-36.4, "-36.4"},      {1e-4, "0.0001"},    {1.0 / 3.0, "0.3333333333333333"},
        {5e-324, "5e-324"},    {DBL_MAX, "1.7976931348623157e308"},     {123456789012345.0, "123456789012345"},
        {0.30000000000000004, "0.30000000000000004"}, {NAN, "null"},     {INFINITY, "null"},
        {-INFINITY, "null"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        size_t n = codec_format_real(cases[i].v, b);
        CHECK_STR_EQ(b, cases[i].text);
        CHECK_INT_EQ(n, strlen(cases[i].text));
    }
    /* Random bit patterns and values of simulation size: exact round trip, and the same text as
     * the slow definition. */
    uint64_t x = 0x9e3779b97f4a7c15ull;
    int bad_trip = 0, bad_text = 0;
    char want[64];
    for (int i = 0; i < 60000; ++i) {
        double v;
        if (i % 3 == 0) {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            memcpy(&v, &x, sizeof v);
        } else if (i % 3 == 1) {
            v = sin(0.37 * i) * pow(10.0, (i % 29) - 14);
        } else {
            v = (double)(i % 977) / 64.0 + (double)(i % 7) * 1e-3; /* short decimals */
        }
        if (!isfinite(v))
            continue;
        codec_format_real(v, b);
        reference_format(v, want);
        if (v != 0.0 && strtod(b, NULL) != v)
            ++bad_trip;
        if (strcmp(b, want) != 0 && bad_text++ < 5)
            fprintf(stderr, "format %.17g: \"%s\", reference \"%s\"\n", v, b, want);
    }
    CHECK_INT_EQ(bad_trip, 0);
    CHECK_INT_EQ(bad_text, 0);
    /* Digits whose cut is exactly half-way fall back to the C library's rounding. */
    const double halves[] = {0.125, 2.5e-5, 1.0000000000000002, 9.5, 0.95, 1e23, 5e-324, 2.2250738585072014e-308};
    for (size_t i = 0; i < sizeof halves / sizeof halves[0]; ++i) {
        codec_format_real(halves[i], b);
        reference_format(halves[i], want);
        CHECK_STR_EQ(b, want);
    }
}

static void test_dumps(void)
{
    json_t *v = json_pack("{s:f, s:[i, f, s, b, n], s:{s:f, s:s}}", "zeta", 0.1, "alpha", 7, 1.25,
                          "q\"\\\n\x01", 1, "mid", "b", 2.5e-7, "a", "x");
    char *c = codec_dumps(v, 0, 1);
    CHECK_STR_EQ(c, "{\"alpha\":[7,1.25,\"q\\\"\\\\\\n\\u0001\",true,null],\"mid\":{\"a\":\"x\","
                    "\"b\":2.5e-7},\"zeta\":0.1}");
    char *p = codec_dumps(v, 2, 0);
    CHECK_STR_EQ(p, "{\n  \"zeta\": 0.1,\n  \"alpha\": [7, 1.25, \"q\\\"\\\\\\n\\u0001\", true, "
                    "null],\n  \"mid\": {\n    \"b\": 2.5e-7,\n    \"a\": \"x\"\n  }\n}");
    free(c);
    free(p);
    json_decref(v);
}

/* ---------------------------------------------------------------------------------------------
 * Scene decoding.
 * ------------------------------------------------------------------------------------------- */
static void test_defaults_round_trip(void)
{
    arch_scene def, sc, back;
    arch_error err;
    arch_scene_init(&def);
    CHECK_INT_EQ(decode("{}", &sc, &err), ARCH_OK);
    CHECK(scalars_equal(&sc, &def));
    CHECK(sc.initial.theta == NULL && sc.initial.m == NULL);

    json_t *j = codec_scene_to_json(&def);
    CHECK(j != NULL);
    CHECK(json_object_get(j, "initial") == NULL);
    CHECK_STR_EQ(json_string_value(json_object_get(json_object_get(j, "effects"), "head")),
                 "ellipsoid");
    CHECK(json_is_true(json_object_get(json_object_get(j, "effects"), "end_piece")));
    CHECK(json_is_integer(json_object_get(json_object_get(j, "numerics"), "Q")));
    CHECK_INT_EQ(json_integer_value(json_object_get(json_object_get(j, "numerics"), "Q")), 60);
    CHECK_NEAR(json_real_value(json_object_get(json_object_get(j, "params"), "rho")), 36.4, 0);
    size_t nf;
    arch_scene_fields(&nf);
    size_t total = 0;
    const char *key;
    json_t *sec;
    json_object_foreach(j, key, sec) total += json_object_size(sec);
    CHECK_INT_EQ(total, nf);
    char *text = codec_dumps(j, 2, 0);
    CHECK_INT_EQ(decode(text, &back, &err), ARCH_OK);
    CHECK(scalars_equal(&back, &def));
    free(text);
    json_decref(j);
    arch_scene_fini(&sc);
    arch_scene_fini(&back);

    /* A non-default scene with every kind of field and an initial shape survives the trip. */
    const char *rich = "{\"params\":{\"S\":13.125,\"kappa_c\":2.385,\"rep_head_weight\":\"area\"},"
                       "\"effects\":{\"head\":\"none\",\"end_piece\":false,\"active\":\"constant\"},"
                       "\"numerics\":{\"Q\":25,\"rtol\":3.7e-7,\"jacobian\":\"fd\"},"
                       "\"run\":{\"initial\":\"user\",\"t_end\":7.25,\"m0\":-0.625},"
                       "\"initial\":{\"theta\":[0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8,0.9,1.0,1.1,1.2,"
                       "1.3,1.4,1.5,1.6,1.7,1.8,1.9,2.0,2.1,2.2,2.3,2.4,2.5],\"x0\":[0.375,-1.5]}}";
    CHECK_INT_EQ(decode(rich, &sc, &err), ARCH_OK);
    CHECK_NEAR(sc.params.kappa_c, 2.385, 0);
    CHECK_INT_EQ(sc.params.rep_head_weight, ARCH_REP_HEAD_AREA);
    CHECK_INT_EQ(sc.effects.head, ARCH_HEAD_NONE);
    CHECK_INT_EQ(sc.effects.end_piece, 0);
    CHECK_INT_EQ(sc.numerics.Q, 25);
    CHECK_INT_EQ(sc.numerics.jacobian, ARCH_JACOBIAN_FD);
    CHECK_INT_EQ(sc.initial.n_theta, 25);
    CHECK_NEAR(sc.initial.theta[24], 2.5, 0);
    CHECK_NEAR(sc.initial.x0[1], -1.5, 0);
    j = codec_scene_to_json(&sc);
    text = codec_dumps(j, 0, 0);
    CHECK_INT_EQ(decode(text, &back, &err), ARCH_OK);
    CHECK(scalars_equal(&back, &sc));
    CHECK_INT_EQ(back.initial.n_theta, 25);
    CHECK(back.initial.theta && memcmp(back.initial.theta, sc.initial.theta, 25 * sizeof(double)) == 0);
    CHECK(back.initial.m == NULL);
    CHECK_NEAR(back.initial.x0[0], 0.375, 0);
    char *c1 = codec_scene_canonical(&sc), *c2 = codec_scene_canonical(&back);
    CHECK_STR_EQ(c1, c2);
    free(c1);
    free(c2);
    free(text);
    json_decref(j);
    arch_scene_fini(&sc);
    arch_scene_fini(&back);

    /* ell = 1 (the closed end of its range) is the same as no end piece. */
    CHECK_INT_EQ(decode("{\"params\":{\"ell\":1}}", &sc, &err), ARCH_OK);
    size_t n_m_ell1 = arch_scene_n_m(&sc);
    arch_scene_fini(&sc);
    CHECK_INT_EQ(decode("{\"effects\":{\"end_piece\":false}}", &sc, &err), ARCH_OK);
    CHECK_INT_EQ(n_m_ell1, arch_scene_n_m(&sc));
    arch_scene_fini(&sc);

    /* A count given as an integral real. */
    CHECK_INT_EQ(decode("{\"numerics\":{\"Q\":60.0}}", &sc, &err), ARCH_OK);
    CHECK_INT_EQ(sc.numerics.Q, 60);
    arch_scene_fini(&sc);
}

typedef struct {
    const char *text;
    const char *field;   /* exact err.field */
    const char *message; /* substring of err.message */
} bad_case;

static const bad_case bad_scenes[] = {
    /* syntax and encoding: field "" */
    {"", "", "invalid JSON"},
    {"{\"params\":{\"S\":18}", "", "invalid JSON at line 1"},
    {"{} trailing", "", "end of file expected"},
    {"{}{}", "", "end of file expected"},
    {"{\"params\":{\"S\":18, \"S\":17}}", "", "duplicate key"},
    {"{\"params\":{}, \"params\":{}}", "", "duplicate key"},
    {"{\"params\":{\"S\":NaN}}", "", "invalid JSON"},
    {"{\"params\":{\"S\":Infinity}}", "", "invalid JSON"},
    {"{\"params\":{\"S\":1e999}}", "", "invalid JSON"},
    {"{\"effects\":{\"head\":\"\xff\xfe\"}}", "", "invalid UTF-8"},
    {"{\"effects\":{\"head\":\"n\\u0000ne\"}}", "", "invalid JSON"},
    {"{'params':{}}", "", "invalid JSON"},
    /* shape */
    {"[]", "", "must be a JSON object (got array)"},
    {"{\"params\":[]}", "params", "params must be an object (got array)"},
    {"{\"run\":3}", "run", "run must be an object (got integer)"},
    {"{\"initial\":\"x\"}", "initial", "initial must be an object (got string)"},
    {"{\"parms\":{}}", "parms", "unknown section; allowed: params, effects, numerics, run, units, initial"},
    {"{\"a b\":{}}", "[\"a b\"]", "unknown section"},
    /* unknown keys */
    {"{\"params\":{\"kappa\":1}}", "params.kappa", "allowed: S, rho, M, kappa_c"},
    {"{\"effects\":{\"Head\":\"none\"}}", "effects.Head", "unknown key; allowed: hydrodynamics"},
    {"{\"numerics\":{\"q\":40}}", "numerics.q", "allowed: accuracy, Q, head_nf"},
    {"{\"run\":{\"t_end\":5, \"t.end\":5}}", "run[\"t.end\"]", "unknown key"},
    {"{\"initial\":{\"phi\":[1]}}", "initial.phi", "allowed: theta, m, x0"},
    /* types */
    {"{\"params\":{\"S\":\"18\"}}", "params.S", "must be a number (got string)"},
    {"{\"params\":{\"rho\":null}}", "params.rho", "must be a number (got null)"},
    {"{\"params\":{\"M\":true}}", "params.M", "must be a number (got true)"},
    {"{\"numerics\":{\"Q\":40.5}}", "numerics.Q", "must be an integer (got 40.5)"},
    {"{\"numerics\":{\"Q\":\"40\"}}", "numerics.Q", "must be an integer (got string)"},
    {"{\"numerics\":{\"Q\":-20}}", "numerics.Q", "must be an integer in [4, 400]"},
    {"{\"run\":{\"max_steps\":1e300}}", "run.max_steps", "must be an integer in [0, 1e+09]"},
    {"{\"effects\":{\"head\":\"sphere\"}}", "effects.head",
     "must be one of \"ellipsoid\", \"none\" (got \"sphere\")"},
    {"{\"effects\":{\"repulsion\":1}}", "effects.repulsion",
     "must be a string, one of \"on\", \"off\", \"auto\" (got integer)"},
    {"{\"effects\":{\"end_piece\":1}}", "effects.end_piece", "must be true or false (got integer)"},
    {"{\"effects\":{\"end_piece\":\"true\"}}", "effects.end_piece", "must be true or false (got string)"},
    /* initial arrays */
    {"{\"run\":{\"initial\":\"user\"},\"initial\":{\"theta\":[]}}", "initial.theta",
     "non-empty array of numbers (got an array of length 0)"},
    {"{\"initial\":{\"theta\":{}}}", "initial.theta", "non-empty array of numbers (got object)"},
    {"{\"initial\":{\"theta\":[0.1,0.2,0.3,\"x\"]}}", "initial.theta[3]",
     "initial.theta[3] must be a number (got string)"},
    {"{\"initial\":{\"m\":[1,null]}}", "initial.m[1]", "must be a number (got null)"},
    {"{\"initial\":{\"x0\":[1]}}", "initial.x0", "array of 2 numbers (got an array of length 1)"},
    {"{\"initial\":{\"x0\":[1,2,3]}}", "initial.x0", "array of 2 numbers"},
    {"{\"initial\":{\"x0\":[1,false]}}", "initial.x0[1]", "must be a number (got false)"},
    /* ranges and cross-field rules: arch_scene_validate */
    {"{\"params\":{\"S\":0}}", "params.S", "params.S must be a finite number in (0, 100]"},
    {"{\"params\":{\"rho\":0.5}}", "params.rho", "[1, 1000]"},
    {"{\"numerics\":{\"Q\":30}}", "numerics.Q", "ell*Q must be an integer"},
    {"{\"numerics\":{\"head_nf\":3}}", "numerics.head_nf", "must be even"},
    {"{\"numerics\":{\"head_nf\":6, \"head_nq\":4}}", "numerics.head_nq", "at least numerics.head_nf"},
    {"{\"params\":{\"rep_exclusion_eps\":2}}", "params.rep_exclusion_eps", "at least params.rep_cutoff_eps"},
    {"{\"run\":{\"t_end\":1, \"output_dt\":2}}", "run.output_dt", "must not exceed run.t_end"},
    {"{\"run\":{\"m0\":0}}", "run.m0", "must be non-zero"},
    {"{\"effects\":{\"anchor\":\"clamped\",\"head\":\"none\"}}", "effects.anchor", "effects.anchor: "},
    {"{\"run\":{\"initial\":\"user\"}}", "initial.theta", "must hold numerics.Q = 60 tangent angles (got 0)"},
    {"{\"initial\":{\"theta\":[0.5]}}", "initial.theta", "run.initial is not \"user\""},
    {"{\"initial\":{\"m\":[1,2]}}", "initial.m", "must hold 57 active moments (got 2)"},
};

static void test_bad_scenes(void)
{
    size_t n = sizeof bad_scenes / sizeof bad_scenes[0];
    CHECK(n >= 25);
    for (size_t i = 0; i < n; ++i) {
        arch_scene sc;
        arch_error err;
        arch_status rc = decode(bad_scenes[i].text, &sc, &err);
        CHECK_INT_EQ(rc, ARCH_EINVAL);
        CHECK_INT_EQ(err.code, ARCH_EINVAL);
        CHECK_STR_EQ(err.field, bad_scenes[i].field);
        if (!strstr(err.message, bad_scenes[i].message)) {
            CHECK(!"message");
            fprintf(stderr, "  case %zu %s: message \"%s\" lacks \"%s\"\n", i, bad_scenes[i].text,
                    err.message, bad_scenes[i].message);
        }
        /* Failure leaves the scene finalised. */
        CHECK(sc.initial.theta == NULL && sc.initial.m == NULL);
    }
    /* A value that fails validation through the JSON object entry point too. */
    json_t *j = json_pack("{s:{s:f}}", "params", "kappa_c", -2.5);
    arch_scene sc;
    arch_error err;
    CHECK_INT_EQ(codec_scene_from_json(j, &sc, &err), ARCH_EINVAL);
    CHECK_STR_EQ(err.field, "params.kappa_c");
    json_decref(j);
    CHECK_INT_EQ(codec_scene_from_json(NULL, &sc, &err), ARCH_EINVAL);
    CHECK_STR_EQ(err.field, "");
}

/* ---------------------------------------------------------------------------------------------
 * Canonical text and cache key.
 * ------------------------------------------------------------------------------------------- */
static void test_canonical(void)
{
    const char *spellings[] = {
        "{\"params\":{\"kappa_c\":1.5}}",
        "{\"params\":{\"kappa_c\":1.50}}",
        "{\"params\":{\"kappa_c\":15e-1}}",
        "{ \"params\" : { \"kappa_c\" : 0.15E1 } }",
        "{\"run\":{},\"params\":{\"S\":18,\"kappa_c\":1.5000000000000000}}",
        "{}",
    };
    char *ref = canonical_of(spellings[0]);
    CHECK(ref != NULL);
    for (size_t i = 1; i < sizeof spellings / sizeof spellings[0]; ++i) {
        char *c = canonical_of(spellings[i]);
        CHECK_STR_EQ(c, ref);
        free(c);
    }
    /* Compact, sorted, shortest numbers. */
    CHECK(ref && strncmp(ref, "{\"effects\":{\"active\":\"arch\",", 28) == 0);
    CHECK(ref && strstr(ref, "\"kappa_c\":1.5,") != NULL);
    CHECK(ref && strstr(ref, "\"output_dt\":0.1,") != NULL);
    CHECK(ref && strstr(ref, "\"Q\":60,") != NULL);
    CHECK(ref && strchr(ref, ' ') == NULL && strchr(ref, '\n') == NULL);
    char *other = canonical_of("{\"params\":{\"kappa_c\":1.5000000000000002}}");
    CHECK(other && ref && strcmp(other, ref) != 0);
    CHECK(other && strstr(other, "\"kappa_c\":1.5000000000000002,") != NULL);
    free(other);
    free(ref);
}

/* Hex SHA-256 of a || b, computed here independently of key.c. */
static void sha_hex(const char *a, const char *b, char out[65])
{
    struct sha256_ctx ctx;
    uint8_t d[SHA256_DIGEST_SIZE];
    sha256_init(&ctx);
    sha256_update(&ctx, strlen(a), (const uint8_t *)a);
    sha256_update(&ctx, strlen(b), (const uint8_t *)b);
    sha256_digest(&ctx, sizeof d, d);
    for (int i = 0; i < 32; ++i)
        snprintf(out + 2 * i, 3, "%02x", d[i]);
}

static void expected_key(const char *lineage, const char *canonical, char out[65])
{
    char head[160];
    snprintf(head, sizeof head, "archsim-key/1\n%d\n%s\n", ARCH_MODEL_VERSION, lineage);
    sha_hex(head, canonical, out);
}

static void perturb(arch_scene *sc, const arch_field *f)
{
    char *p = (char *)sc + f->offset;
    if (strcmp(f->path, "numerics.accuracy") == 0) { /* a label: it changes through its preset */
        arch_accuracy_apply(sc, ARCH_ACCURACY_ACCURATE);
        return;
    }
    switch (f->type) {
    case ARCH_FIELD_REAL: *(double *)p = *(double *)p * 1.0625 + 0.0078125; break;
    case ARCH_FIELD_COUNT: *(size_t *)p += 1; break;
    case ARCH_FIELD_ENUM: {
        int n = 0;
        while (f->names[n])
            ++n;
        *(int *)p = (*(int *)p + 1) % n;
        break;
    }
    case ARCH_FIELD_BOOL: *(int *)p = !*(int *)p; break;
    }
}

/* Golden values of the default scene (arch_scene_init), written down by hand from
 * `archsim scene --defaults --key` and `archsim scene --defaults --canonical | head -c -1 |
 * sha256sum` (the text without its trailing newline). They change only on purpose: when ARCH_MODEL_VERSION is bumped, or when
 * the canonical text changes deliberately (a new scene field, a changed default, a changed
 * number format). Then update all three here in the same commit, together with the example in
 * docs/cache.md; every cached result of the old key is orphaned (docs/cache.md, "What is, and is
 * not, in the key"). */
#define GOLDEN_MODEL_VERSION 7
#define GOLDEN_CANONICAL_SHA256 "52a2439bf591a59f2666d9206748d29869ba8567e83f8817ec7b8ba6684e4a15"
#define GOLDEN_KEY "6238e50c9e9d5c17c75de313703860e398381cbd173990aab05cae51fe815bd5"

static void test_golden_key(void)
{
    arch_scene sc;
    arch_scene_init(&sc);
    char key[65] = "", canon_sha[65] = "";
    CHECK_INT_EQ(codec_cache_key(&sc, NULL, key), ARCH_OK);
    char *canon = codec_scene_canonical(&sc);
    CHECK(canon != NULL);
    if (canon)
        sha_hex(canon, "", canon_sha);
    free(canon);
    const int version_moved = ARCH_MODEL_VERSION != GOLDEN_MODEL_VERSION;
    const int text_moved = strcmp(canon_sha, GOLDEN_CANONICAL_SHA256) != 0;
    CHECK_INT_EQ(ARCH_MODEL_VERSION, GOLDEN_MODEL_VERSION);
    CHECK_STR_EQ(canon_sha, GOLDEN_CANONICAL_SHA256);
    CHECK_STR_EQ(key, GOLDEN_KEY);
    if (version_moved || text_moved || strcmp(key, GOLDEN_KEY) != 0)
        fprintf(stderr,
                "test_golden_key: the default scene's cache key changed (%s%s%s).\n"
                "  If that is on purpose (ARCH_MODEL_VERSION bumped, or the canonical scene text\n"
                "  changed deliberately: a new field, a changed default or number format), update\n"
                "  GOLDEN_MODEL_VERSION, GOLDEN_CANONICAL_SHA256 and GOLDEN_KEY in\n"
                "  tests/unit/test_codec.c to the values printed below, and docs/cache.md's example.\n"
                "  If not, the change orphans every cached result: undo it.\n"
                "  now: model version %d, canonical sha256 %s, key %s\n",
                version_moved ? "model version moved" : "",
                version_moved && text_moved ? ", " : "",
                text_moved ? "canonical text moved" : (version_moved ? "" : "key recipe moved"),
                ARCH_MODEL_VERSION, canon_sha, key);
    arch_scene_fini(&sc);
}

static void test_cache_key(void)
{
    arch_scene sc;
    arch_scene_init(&sc);
    char k1[65], k2[65], want[65];
    CHECK_INT_EQ(codec_cache_key(&sc, NULL, k1), ARCH_OK);
    CHECK_INT_EQ(strlen(k1), 64);
    CHECK_INT_EQ(strspn(k1, "0123456789abcdef"), 64);
    CHECK_INT_EQ(codec_cache_key(&sc, "parabola", k2), ARCH_OK);
    CHECK_STR_EQ(k1, k2);
    char *canon = codec_scene_canonical(&sc);
    expected_key("parabola", canon, want);
    CHECK_STR_EQ(k1, want);
    free(canon);

    /* Same scene spelt differently: same key. */
    arch_scene a;
    arch_error err;
    char spelt[160];
    snprintf(spelt, sizeof spelt, "{\"run\":{\"t_end\":%.6e},\"params\":{\"M\":%.3e}}", sc.run.t_end,
             sc.params.M); /* the defaults, spelt out differently */
    CHECK_INT_EQ(decode(spelt, &a, &err), ARCH_OK);
    CHECK_INT_EQ(codec_cache_key(&a, NULL, k2), ARCH_OK);
    CHECK_STR_EQ(k1, k2);
    arch_scene_fini(&a);

    /* Every field changes the key, and all the perturbed keys differ from each other. */
    size_t n;
    const arch_field *f = arch_scene_fields(&n);
    char (*keys)[65] = calloc(n + 1, sizeof *keys);
    memcpy(keys[n], k1, 65);
    for (size_t i = 0; i < n; ++i) {
        arch_scene_init(&a);
        perturb(&a, &f[i]);
        CHECK_INT_EQ(codec_cache_key(&a, NULL, keys[i]), ARCH_OK);
    }
    int collisions = 0;
    for (size_t i = 0; i <= n; ++i)
        for (size_t j = i + 1; j <= n; ++j)
            if (strcmp(keys[i], keys[j]) == 0) {
                ++collisions;
                fprintf(stderr, "key collision: %s vs %s\n", i < n ? f[i].path : "default",
                        j < n ? f[j].path : "default");
            }
    CHECK_INT_EQ(collisions, 0);
    free(keys);

    /* Lineage is part of the key; malformed lineage is refused. */
    char parent[65];
    memset(parent, 'a', 64);
    parent[64] = '\0';
    char lin[80];
    snprintf(lin, sizeof lin, "result:%s", parent);
    CHECK_INT_EQ(codec_cache_key(&sc, lin, k2), ARCH_OK);
    CHECK(strcmp(k1, k2) != 0);
    canon = codec_scene_canonical(&sc);
    expected_key(lin, canon, want);
    CHECK_STR_EQ(k2, want);
    free(canon);
    CHECK_INT_EQ(codec_cache_key(&sc, "result:xyz", k2), ARCH_EINVAL);
    CHECK_INT_EQ(codec_cache_key(&sc, "result:AAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAA", k2),
                 ARCH_EINVAL);
    CHECK_INT_EQ(codec_cache_key(&sc, "parabola2", k2), ARCH_EINVAL);
    CHECK_INT_EQ(codec_cache_key(&sc, "", k2), ARCH_EINVAL);

    /* User initial shape: derived lineage hashes the canonical "initial" object. */
    const char *user = "{\"numerics\":{\"Q\":20},\"run\":{\"initial\":\"user\"},\"initial\":{\"theta\":"
                       "[0,0.01,0.02,0.03,0.04,0.05,0.06,0.07,0.08,0.09,0.1,0.11,0.12,0.13,0.14,"
                       "0.15,0.16,0.17,0.18,0.19]}}";
    CHECK_INT_EQ(decode(user, &a, &err), ARCH_OK);
    CHECK_INT_EQ(codec_cache_key(&a, NULL, k1), ARCH_OK);
    json_t *j = codec_scene_to_json(&a);
    char *init = codec_dumps(json_object_get(j, "initial"), 0, 1);
    CHECK_STR_EQ(init, "{\"theta\":[0,0.01,0.02,0.03,0.04,0.05,0.06,0.07,0.08,0.09,0.1,0.11,0.12,"
                       "0.13,0.14,0.15,0.16,0.17,0.18,0.19],\"x0\":[0,0]}");
    char ih[65];
    sha_hex(init, "", ih);
    snprintf(lin, sizeof lin, "user:%s", ih);
    canon = codec_scene_canonical(&a);
    expected_key(lin, canon, want);
    CHECK_STR_EQ(k1, want);
    a.initial.theta[7] += 1e-12;
    CHECK_INT_EQ(codec_cache_key(&a, NULL, k2), ARCH_OK);
    CHECK(strcmp(k1, k2) != 0);
    free(canon);
    free(init);
    json_decref(j);
    arch_scene_fini(&a);
    arch_scene_fini(&sc);
}

/* ---------------------------------------------------------------------------------------------
 * Overrides.
 * ------------------------------------------------------------------------------------------- */
static void test_override(void)
{
    json_t *root = json_object();
    arch_error err;
    arch_scene sc;
    CHECK_INT_EQ(codec_scene_override(root, "params.kappa_c=2.385", &err), ARCH_OK);
    CHECK_INT_EQ(codec_scene_override(root, "effects.head=none", &err), ARCH_OK);
    CHECK_INT_EQ(codec_scene_override(root, "effects.repulsion=\"off\"", &err), ARCH_OK);
    CHECK_INT_EQ(codec_scene_override(root, "effects.end_piece=false", &err), ARCH_OK);
    CHECK_INT_EQ(codec_scene_override(root, "numerics.Q=25", &err), ARCH_OK);
    CHECK_INT_EQ(codec_scene_override(root, "initial.x0=[0.5, -0.25]", &err), ARCH_OK);
    CHECK_INT_EQ(codec_scene_override(root, "params.kappa_c=2.5", &err), ARCH_OK); /* last wins */
    CHECK_INT_EQ(codec_scene_from_json(root, &sc, &err), ARCH_OK);
    CHECK_NEAR(sc.params.kappa_c, 2.5, 0);
    CHECK_INT_EQ(sc.effects.head, ARCH_HEAD_NONE);
    CHECK_INT_EQ(sc.effects.repulsion, ARCH_REPULSION_OFF);
    CHECK_INT_EQ(sc.effects.end_piece, 0);
    CHECK_INT_EQ(sc.numerics.Q, 25);
    CHECK_NEAR(sc.initial.x0[1], -0.25, 0);
    arch_scene_fini(&sc);

    struct {
        const char *set, *field, *message;
    } bad[] = {
        {"params.kappa_c", "", "expected path=value"},
        {"=2.5", "", "expected path=value"},
        {"params.kappa=1", "params.kappa", "unknown key; allowed: S, rho"},
        {"param.S=1", "param", "unknown section"},
        {"S=1", "S", "unknown section"},
        {"initial.phi=[1]", "initial.phi", "allowed: theta, m, x0"},
        {"params.S=abc", "params.S", "is not JSON"},
        {"params.S=", "params.S", "is not JSON"},
        {"params.S=1 2", "params.S", "is not JSON"},
        {"effects.head=\"none", "effects.head", "is not JSON"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
        arch_error_clear(&err);
        CHECK_INT_EQ(codec_scene_override(root, bad[i].set, &err), ARCH_EINVAL);
        CHECK_STR_EQ(err.field, bad[i].field);
        if (!strstr(err.message, bad[i].message)) {
            CHECK(!"override message");
            fprintf(stderr, "  %s: \"%s\" lacks \"%s\"\n", bad[i].set, err.message, bad[i].message);
        }
    }
    /* The type is checked when decoding. */
    CHECK_INT_EQ(codec_scene_override(root, "params.S=\"18\"", &err), ARCH_OK);
    CHECK_INT_EQ(codec_scene_from_json(root, &sc, &err), ARCH_EINVAL);
    CHECK_STR_EQ(err.field, "params.S");
    json_object_set_new(root, "run", json_integer(1));
    CHECK_INT_EQ(codec_scene_override(root, "run.t_end=5", &err), ARCH_EINVAL);
    CHECK_STR_EQ(err.field, "run");
    json_decref(root);
}

/* ---------------------------------------------------------------------------------------------
 * Results.
 * ------------------------------------------------------------------------------------------- */
typedef struct {
    codec_buf b;
    int calls;
    int fail_after; /* 0: never */
} mem_sink;

static int sink_write(void *user, const char *data, size_t len)
{
    mem_sink *s = user;
    ++s->calls;
    if (s->fail_after && s->calls >= s->fail_after)
        return -1;
    codec_buf_put(&s->b, data, len);
    return 0;
}

static double *filled(size_t n, double seed)
{
    double *a = malloc(n * sizeof *a);
    for (size_t i = 0; i < n; ++i)
        a[i] = sin(seed + 0.731 * (double)i) * (1.0 + (double)i / 7.0);
    return a;
}

/* A synthetic result of n samples for scene sc. */
static void fake_result(const arch_scene *sc, size_t n, arch_result *res)
{
    const size_t Q = sc->numerics.Q;
    arch_result_init(res);
    arch_samples *s = &res->samples;
    s->n = s->cap = n;
    s->Q = Q;
    s->n_m = arch_scene_n_m(sc);
    s->t = filled(n, 0.1);
    for (size_t i = 0; i < n; ++i)
        s->t[i] = 0.1 * (double)i;
    s->x0 = filled(n, 0.2);
    s->y0 = filled(n, 0.3);
    s->phi = filled(n, 0.4);
    s->theta = filled(n * Q, 0.5);
    s->m = filled(n * (Q - 1), 0.6);
    s->kappa = filled(n * (Q - 1), 0.7);
    s->x = filled(n * (Q + 1), 0.8);
    s->y = filled(n * (Q + 1), 0.9);
    res->n_state = arch_scene_n_state(sc);
    res->z_final = filled(res->n_state, 1.1);
    res->t_final = 0.1 * (double)(n ? n - 1 : 0);
    res->status = ARCH_ESTEPS;
    res->error.code = ARCH_ESTEPS;
    res->error.t = res->t_final;
    res->error.foreign = -4;
    snprintf(res->error.message, sizeof res->error.message, "step budget of 137 steps spent");
    res->cost.wall = 2.385;
    res->cost.steps = 137;
    res->cost.rhs_evals = 411;
    res->cost.nonlin_iters = 219;
    res->cost.last_step = 3.25e-3;
    res->diag.max_force_imbalance = 4.75e-13;
    res->diag.accepted_force_imbalance = 3.125e-14;
    res->diag.accepted_moment_imbalance = 2.5e-15;
    res->diag.contact_t_first = 13.625;
    res->diag.contact_episodes = 3;
    res->diag.contact_steps = 47;
    res->diag.rcond = 1.0625e-5;
    res->diag.min_dist_head = INFINITY; /* "never computed" travels as null */
    res->stop_reason = ARCH_STOP_MAX_BEATS;
    res->metrics.beating = 1;
    res->metrics.period = 0.1875; /* within t_final: the decoder holds it there */
    res->metrics.wavenumber = 0.8125;
    res->metrics.beats_simulated = 11;
    res->metrics.beat_class = ARCH_CLASS_HYPERACTIVATED;
    res->metrics.stop_reason = ARCH_STOP_MAX_BEATS;
    res->metrics.n_curvature = sc->numerics.Q + 1;
    res->metrics.mean_abs_curvature = filled(res->metrics.n_curvature, 1.3);
    for (size_t j = 0; j < res->metrics.n_curvature; ++j) /* a mean of |kappa|: not negative */
        res->metrics.mean_abs_curvature[j] = fabs(res->metrics.mean_abs_curvature[j]);
    res->metrics.per_beat.n = 11;
    res->metrics.per_beat.t = filled(ARCH_BEAT_SERIES_ARRAYS * 11, 2.385);
    res->metrics.per_beat.t[2 * 11] = NAN; /* the first beat's residual: nothing before it */
    res->metrics.per_beat.rotation = res->metrics.per_beat.t + 5 * 11;
    res->metrics.casa.vcl = 0.34375;
    res->metrics.casa.alh_um = 7.25;
    res->metrics.casa.points = 181;
    res->metrics.casa.motility = ARCH_MOTILITY_SLOW_PROGRESSIVE;
}

static int same_double(double a, double b)
{
    return (isnan(a) && isnan(b)) || a == b;
}

static int arrays_same(const double *a, const double *b, size_t n, const char *what)
{
    for (size_t i = 0; i < n; ++i)
        if (!same_double(a[i], b[i])) {
            fprintf(stderr, "%s[%zu]: %.17g vs %.17g\n", what, i, a[i], b[i]);
            return 0;
        }
    return 1;
}

static void test_result_round_trip(void)
{
    arch_scene sc, sc2;
    arch_error err;
    CHECK_INT_EQ(decode("{\"numerics\":{\"Q\":20,\"head_nf\":2,\"head_nq\":4},\"run\":{\"t_end\":2}}",
                        &sc, &err),
                 ARCH_OK);
    arch_result res, back;
    const size_t n = 7, Q = 20;
    fake_result(&sc, n, &res);
    res.samples.theta[1 * Q + 3] = NAN;
    res.samples.x[2 * (Q + 1)] = INFINITY;
    res.samples.kappa[5] = -INFINITY;
    res.z_final[4] = NAN;
    res.cost.wall_solve = NAN;

    mem_sink sink = {.calls = 0, .fail_after = 0};
    codec_buf_init(&sink.b, NULL, NULL);
    CHECK_INT_EQ(codec_result_write(&sc, &res, sink_write, &sink), ARCH_OK);
    CHECK(sink.b.len > 0 && sink.b.data[sink.b.len - 1] == '\n');
    json_error_t jerr;
    json_t *parsed = json_loadb(sink.b.data, sink.b.len, JSON_REJECT_DUPLICATES, &jerr);
    CHECK(parsed != NULL);
    if (!parsed)
        fprintf(stderr, "result text does not parse: %s\n", jerr.text);
    json_t *tree = codec_result_to_json(&sc, &res);
    CHECK(tree != NULL);
    CHECK(json_equal(parsed, tree));

    /* Non-finite numbers are null, and the shape is as documented. */
    json_t *smp = json_object_get(parsed, "samples");
    CHECK(json_is_null(json_array_get(json_array_get(json_object_get(smp, "theta"), 1), 3)));
    CHECK(json_is_null(json_array_get(json_array_get(json_object_get(smp, "x"), 2), 0)));
    CHECK(json_is_null(json_array_get(json_array_get(json_object_get(smp, "kappa"), 0), 5)));
    CHECK(json_is_null(json_array_get(json_object_get(parsed, "z_final"), 4)));
    CHECK(json_is_null(json_object_get(json_object_get(parsed, "cost"), "wall_solve")));
    CHECK(strstr(sink.b.data, "nan") == NULL && strstr(sink.b.data, "inf") == NULL);
    CHECK_STR_EQ(json_string_value(json_object_get(parsed, "status")), "step_budget");
    json_t *e = json_object_get(parsed, "error");
    CHECK_STR_EQ(json_string_value(json_object_get(e, "code")), "step_budget");
    CHECK_STR_EQ(json_string_value(json_object_get(e, "message")), "step budget of 137 steps spent");
    CHECK(json_is_null(json_object_get(e, "field")));
    CHECK_INT_EQ(json_integer_value(json_object_get(smp, "Q")), 20);
    CHECK_INT_EQ(json_integer_value(json_object_get(smp, "n_m")), 19);
    CHECK_INT_EQ(json_array_size(json_object_get(smp, "s_segments")), 20);
    CHECK_INT_EQ(json_array_size(json_object_get(smp, "s_joints")), 19);
    CHECK_NEAR(json_number_value(json_array_get(json_object_get(smp, "s_segments"), 0)), 0.025, 1e-15);
    CHECK_NEAR(json_number_value(json_array_get(json_object_get(smp, "s_joints"), 18)), 0.95, 1e-15);
    CHECK_INT_EQ(json_array_size(json_object_get(smp, "t")), 7);
    CHECK_INT_EQ(json_array_size(json_array_get(json_object_get(smp, "m"), 6)), 19);
    CHECK_INT_EQ(json_array_size(json_array_get(json_object_get(smp, "y"), 6)), 21);
    /* One sample's values, counted over the arrays written: the width the daemon's size limit
     * estimates with (arch_sample_width, 5 Q + 4). */
    static const char *const arrays[] = {"t",     "x0",    "y0", "phi", "theta",
                                         "m",     "kappa", "x",  "y"};
    size_t one = 0;
    for (size_t k = 0; k < sizeof arrays / sizeof arrays[0]; ++k) {
        const json_t *col = json_array_get(json_object_get(smp, arrays[k]), 0);
        one += json_is_array(col) ? json_array_size(col) : 1;
    }
    CHECK_INT_EQ(one, arch_sample_width(Q));
    CHECK_INT_EQ(arch_sample_width(Q), 5 * Q + 4);
    CHECK_INT_EQ(json_integer_value(json_object_get(json_object_get(parsed, "cost"), "steps")), 137);
    CHECK_INT_EQ(json_integer_value(json_object_get(parsed, "model_version")), ARCH_MODEL_VERSION);

    /* Decode and compare everything. */
    arch_status back_rc = codec_result_from_json(parsed, &sc2, &back, &err);
    if (back_rc != ARCH_OK)
        fprintf(stderr, "decode: %s: %s\n", err.field, err.message);
    CHECK_INT_EQ(back_rc, ARCH_OK);
    CHECK(scalars_equal(&sc, &sc2));
    CHECK_INT_EQ(back.status, ARCH_ESTEPS);
    CHECK_INT_EQ(back.error.code, ARCH_ESTEPS);
    CHECK_INT_EQ(back.error.foreign, -4);
    CHECK_NEAR(back.error.t, res.t_final, 0);
    CHECK_STR_EQ(back.error.message, res.error.message);
    CHECK_NEAR(back.t_final, res.t_final, 0);
    CHECK_INT_EQ(back.cost.steps, 137);
    CHECK_INT_EQ(back.cost.rhs_evals, 411);
    CHECK_NEAR(back.cost.wall, 2.385, 0);
    CHECK(isnan(back.cost.wall_solve));
    CHECK_NEAR(back.diag.max_force_imbalance, 4.75e-13, 0);
    CHECK_NEAR(back.diag.accepted_force_imbalance, 3.125e-14, 0);
    CHECK_NEAR(back.diag.accepted_moment_imbalance, 2.5e-15, 0);
    CHECK_NEAR(back.diag.contact_t_first, 13.625, 0);
    CHECK_INT_EQ(back.diag.contact_episodes, 3);
    CHECK_INT_EQ(back.diag.contact_steps, 47);
    CHECK_NEAR(back.diag.rcond, 1.0625e-5, 0);
    CHECK(isnan(back.diag.min_dist_head));
    CHECK_INT_EQ(back.stop_reason, ARCH_STOP_MAX_BEATS);
    CHECK_INT_EQ(back.metrics.beating, 1);
    CHECK_NEAR(back.metrics.period, 0.1875, 0);
    CHECK_NEAR(back.metrics.wavenumber, 0.8125, 0);
    CHECK(isnan(back.metrics.yaw)); /* NaN from arch_metrics_init, written as null */
    CHECK_INT_EQ(back.metrics.beats_simulated, 11);
    CHECK_INT_EQ(back.metrics.beat_class, ARCH_CLASS_HYPERACTIVATED);
    CHECK_INT_EQ(back.metrics.stop_reason, ARCH_STOP_MAX_BEATS);
    CHECK_INT_EQ(back.metrics.n_curvature, Q + 1);
    CHECK(arrays_same(back.metrics.mean_abs_curvature, res.metrics.mean_abs_curvature, Q + 1,
                      "mean_abs_curvature"));
    CHECK_INT_EQ(back.metrics.per_beat.n, 11);
    CHECK(back.metrics.per_beat.t &&
          arrays_same(back.metrics.per_beat.t, res.metrics.per_beat.t, ARCH_BEAT_SERIES_ARRAYS * 11,
                      "per_beat"));
    CHECK(back.metrics.per_beat.rotation == back.metrics.per_beat.t + 5 * 11);
    CHECK(isnan(back.metrics.per_beat.residual[0]));
    CHECK_STR_EQ(json_string_value(json_object_get(parsed, "stop_reason")), "max_beats");
    CHECK_STR_EQ(json_string_value(json_object_get(json_object_get(parsed, "metrics"), "beat_class")),
                 "hyperactivated");
    CHECK(json_is_null(json_object_get(json_object_get(parsed, "metrics"), "yaw")));
    CHECK_NEAR(back.metrics.casa.vcl, 0.34375, 0);
    CHECK_NEAR(back.metrics.casa.alh_um, 7.25, 0);
    CHECK_INT_EQ(back.metrics.casa.points, 181);
    CHECK(isnan(back.metrics.casa.bcf_hz));
    CHECK_INT_EQ(back.metrics.casa.motility, ARCH_MOTILITY_SLOW_PROGRESSIVE);
    CHECK_STR_EQ(json_string_value(json_object_get(
                     json_object_get(json_object_get(parsed, "metrics"), "casa"), "motility")),
                 "slow_progressive");
    CHECK_INT_EQ(back.samples.n, n);
    CHECK_INT_EQ(back.samples.Q, Q);
    CHECK_INT_EQ(back.samples.n_m, 19);
    CHECK(arrays_same(back.samples.t, res.samples.t, n, "t"));
    CHECK(arrays_same(back.samples.x0, res.samples.x0, n, "x0"));
    CHECK(arrays_same(back.samples.y0, res.samples.y0, n, "y0"));
    CHECK(arrays_same(back.samples.phi, res.samples.phi, n, "phi"));
    CHECK(arrays_same(back.samples.theta, res.samples.theta, n * Q, "theta"));
    CHECK(arrays_same(back.samples.m, res.samples.m, n * (Q - 1), "m"));
    CHECK(arrays_same(back.samples.x, res.samples.x, 2 * (Q + 1), "x")); /* before the inf row */
    CHECK(isnan(back.samples.x[2 * (Q + 1)]));
    CHECK(arrays_same(back.samples.y, res.samples.y, n * (Q + 1), "y"));
    CHECK(isnan(back.samples.kappa[5]));
    CHECK_INT_EQ(back.n_state, res.n_state);
    CHECK(arrays_same(back.z_final, res.z_final, res.n_state, "z_final"));
    arch_result_fini(&back);
    arch_scene_fini(&sc2);

    /* Malformed results name the path. */
    struct {
        const char *pointer; /* what to break */
        const char *field;
    } breaks[] = {
        {"theta_row", "samples.theta[4]"}, {"t_elem", "samples.t[2]"}, {"Q", "samples.Q"},
        {"status", "status"},             {"scene", "scene.params.S"}, {"cost", "cost.steps"},
        {"diag", "diagnostics.rcond"},     {"missing", "samples"},
        {"class", "metrics.beat_class"},   {"stop", "stop_reason"},
        {"beats", "metrics.beats_simulated"}, {"casa", "metrics.casa.alh"},
        {"motility", "metrics.casa.motility"}, {"per_beat_short", "metrics.per_beat.rotation"},
        {"per_beat_extra", "metrics.per_beat"},
    };
    for (size_t i = 0; i < sizeof breaks / sizeof breaks[0]; ++i) {
        json_t *c = json_deep_copy(parsed);
        json_t *cs = json_object_get(c, "samples");
        const char *w = breaks[i].pointer;
        if (strcmp(w, "theta_row") == 0)
            json_array_remove(json_array_get(json_object_get(cs, "theta"), 4), 0);
        else if (strcmp(w, "t_elem") == 0)
            json_array_set_new(json_object_get(cs, "t"), 2, json_string("x"));
        else if (strcmp(w, "Q") == 0)
            json_object_set_new(cs, "Q", json_integer(40));
        else if (strcmp(w, "status") == 0)
            json_object_set_new(c, "status", json_string("exploded"));
        else if (strcmp(w, "scene") == 0)
            json_object_set_new(json_object_get(json_object_get(c, "scene"), "params"), "S",
                                json_integer(-3));
        else if (strcmp(w, "cost") == 0)
            json_object_set_new(json_object_get(c, "cost"), "steps", json_real(1.5));
        else if (strcmp(w, "class") == 0)
            json_object_set_new(json_object_get(c, "metrics"), "beat_class", json_string("wild"));
        else if (strcmp(w, "stop") == 0)
            json_object_set_new(c, "stop_reason", json_integer(3));
        else if (strcmp(w, "beats") == 0)
            json_object_set_new(json_object_get(c, "metrics"), "beats_simulated", json_integer(-2));
        else if (strcmp(w, "casa") == 0)
            json_object_set_new(json_object_get(json_object_get(c, "metrics"), "casa"), "alh",
                                json_string("wide"));
        else if (strcmp(w, "motility") == 0)
            json_object_set_new(json_object_get(json_object_get(c, "metrics"), "casa"), "motility",
                                json_string("fast"));
        else if (strcmp(w, "per_beat_short") == 0)
            json_array_remove(
                json_object_get(json_object_get(json_object_get(c, "metrics"), "per_beat"),
                                "rotation"),
                3);
        else if (strcmp(w, "per_beat_extra") == 0)
            json_object_set_new(json_object_get(json_object_get(c, "metrics"), "per_beat"), "spin",
                                json_array());
        else if (strcmp(w, "diag") == 0)
            json_object_set_new(json_object_get(c, "diagnostics"), "rcond", json_string("1"));
        else
            json_object_del(c, "samples");
        arch_error_clear(&err);
        CHECK_INT_EQ(codec_result_from_json(c, &sc2, &back, &err), ARCH_EINVAL);
        CHECK_STR_EQ(err.field, breaks[i].field);
        CHECK(back.samples.t == NULL && back.samples.n == 0);
        json_decref(c);
    }

    /* A failing sink stops the writer with ARCH_EINTERNAL; inconsistent samples are EINVAL. */
    mem_sink bad = {.calls = 0, .fail_after = 1};
    codec_buf_init(&bad.b, NULL, NULL);
    arch_result big;
    fake_result(&sc, 600, &big);
    CHECK_INT_EQ(codec_result_write(&sc, &big, sink_write, &bad), ARCH_EINTERNAL);
    CHECK_INT_EQ(bad.calls, 1);
    codec_buf_fini(&bad.b);
    big.samples.Q = 40;
    CHECK_INT_EQ(codec_result_write(&sc, &big, sink_write, &sink), ARCH_EINVAL);
    CHECK(codec_result_to_json(&sc, &big) == NULL);
    big.samples.Q = 20;
    arch_result_fini(&big);

    /* An empty result (the run failed before its first sample) encodes and decodes. */
    arch_result empty;
    arch_result_init(&empty);
    empty.status = ARCH_EINTERNAL;
    json_t *ej = codec_result_to_json(&sc, &empty);
    CHECK(ej != NULL);
    CHECK_INT_EQ(codec_result_from_json(ej, &sc2, &back, &err), ARCH_OK);
    CHECK_INT_EQ(back.status, ARCH_EINTERNAL);
    CHECK_INT_EQ(back.samples.n, 0);
    CHECK_STR_EQ(back.error.message, arch_strerror(ARCH_EINTERNAL));
    arch_result_fini(&back);
    arch_scene_fini(&sc2);
    json_decref(ej);

    json_decref(parsed);
    json_decref(tree);
    codec_buf_fini(&sink.b);
    arch_result_fini(&res);
    arch_scene_fini(&sc);
}

static int count_sink(void *user, const char *data, size_t len)
{
    (void)data;
    *(size_t *)user += len;
    return 0;
}

/* Not an assertion (timings are noisy): the figure for 10^4 samples at Q = 40. */
static void report_result_speed(void)
{
    arch_scene sc;
    arch_scene_init(&sc);
    arch_result res;
    fake_result(&sc, 10000, &res);
    size_t bytes = 0;
    struct timespec a, b;
    clock_gettime(CLOCK_MONOTONIC, &a);
    CHECK_INT_EQ(codec_result_write(&sc, &res, count_sink, &bytes), ARCH_OK);
    clock_gettime(CLOCK_MONOTONIC, &b);
    double s = (double)(b.tv_sec - a.tv_sec) + 1e-9 * (double)(b.tv_nsec - a.tv_nsec);
    fprintf(stderr, "result stream: 10^4 samples x Q=40: %.1f MB in %.2f s (this build's flags)\n",
            (double)bytes / 1e6, s);
    CHECK(bytes > 10000u * 200u * 10u);
    arch_result_fini(&res);
    arch_scene_fini(&sc);
}

static void test_error_json(void)
{
    arch_error e, back;
    arch_error_clear(&e);
    e.code = ARCH_ECVODE;
    e.foreign = -3;
    e.t = 12.875;
    snprintf(e.field, sizeof e.field, "numerics.rtol");
    snprintf(e.message, sizeof e.message, "CVode returned CV_ERR_FAILURE at t = 12.875");
    json_t *j = codec_error_to_json(&e);
    CHECK_STR_EQ(json_string_value(json_object_get(j, "code")), "cvode");
    CHECK_STR_EQ(json_string_value(json_object_get(j, "field")), "numerics.rtol");
    CHECK_NEAR(json_number_value(json_object_get(j, "t")), 12.875, 0);
    CHECK_INT_EQ(json_integer_value(json_object_get(j, "foreign")), -3);
    CHECK_INT_EQ(codec_error_from_json(j, &back), ARCH_OK);
    CHECK_INT_EQ(back.code, ARCH_ECVODE);
    CHECK_INT_EQ(back.foreign, -3);
    CHECK_STR_EQ(back.field, "numerics.rtol");
    CHECK_STR_EQ(back.message, e.message);
    json_decref(j);

    arch_error_clear(&e);
    e.code = ARCH_EINVAL;
    j = codec_error_to_json(&e);
    CHECK(json_is_null(json_object_get(j, "t")));
    CHECK(json_is_null(json_object_get(j, "field")));
    CHECK_STR_EQ(json_string_value(json_object_get(j, "message")), arch_strerror(ARCH_EINVAL));
    json_decref(j);
    j = codec_error_to_json(NULL);
    CHECK_STR_EQ(json_string_value(json_object_get(j, "code")), "internal");
    json_decref(j);
    j = json_pack("{s:s, s:s}", "code", "kaboom", "message", "x");
    CHECK_INT_EQ(codec_error_from_json(j, &back), ARCH_EINVAL);
    CHECK_STR_EQ(back.field, "code");
    json_decref(j);
}

/* "" or a JSON path as codec.h defines it: ident or ["key"], then .ident, ["key"] or [n]. */
static int path_syntax_ok(const char *p)
{
    int first = 1;
    while (*p) {
        if (*p == '[') {
            ++p;
            if (*p == '"') {
                for (++p; *p && *p != '"'; ++p)
                    if (*p == '\\' && p[1])
                        ++p;
                if (*p++ != '"')
                    return 0;
            } else {
                if (*p < '0' || *p > '9')
                    return 0;
                while (*p >= '0' && *p <= '9')
                    ++p;
            }
            if (*p++ != ']')
                return 0;
        } else {
            if (!first && *p++ != '.')
                return 0;
            if (!((*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') || *p == '_'))
                return 0;
            while ((*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') || (*p >= '0' && *p <= '9') ||
                   *p == '_')
                ++p;
        }
        first = 0;
    }
    return 1;
}

/* Random edits of valid scenes: decoding never fails other than with ARCH_EINVAL and a path
 * rooted in a section (or ""), and every scene it accepts has a canonical text that decodes to
 * the same canonical text (run under ASan/UBSan, this is also a memory-safety check). */
static void test_mutations(void)
{
    const char *seeds[] = {
        "{\"params\":{\"S\":13.125,\"kappa_c\":2.385},\"effects\":{\"head\":\"none\","
        "\"end_piece\":false},\"numerics\":{\"Q\":25},\"run\":{\"t_end\":7.25,\"m0\":-0.625},"
        "\"initial\":{\"x0\":[0.375,-1.5]}}",
        "{\"run\":{\"initial\":\"user\"},\"numerics\":{\"Q\":20,\"head_nf\":2,\"head_nq\":4},"
        "\"initial\":{\"theta\":[0,0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8,0.9,1,1.1,1.2,1.3,1.4,1.5,1.6,"
        "1.7,1.8,1.9]}}",
    };
    static const char alphabet[] = "{}[]\":,.0123456789eE-+ tfnluaxSQ\\\x80\xff";
    uint64_t x = 0x2545f4914f6cdd1dull;
    int bad_rc = 0, bad_field = 0, bad_canon = 0, accepted = 0;
    char text[1024];
    for (int it = 0; it < 6000; ++it) {
        const char *seed = seeds[it % 2];
        size_t n = strlen(seed);
        memcpy(text, seed, n + 1);
        int edits = 1 + (int)(x % 3);
        for (int e = 0; e < edits && n > 1; ++e) {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            size_t at = (size_t)(x >> 8) % n;
            char c = alphabet[(x >> 40) % (sizeof alphabet - 1)];
            switch ((x >> 56) % 4) {
            case 0: text[at] = c; break;                                 /* replace */
            case 1: memmove(text + at, text + at + 1, n - at); --n; break; /* delete */
            case 2:                                                      /* insert */
                if (n + 2 < sizeof text) {
                    memmove(text + at + 1, text + at, n - at + 1);
                    text[at] = c;
                    ++n;
                }
                break;
            default: text[at] = '\0'; n = at; break; /* truncate */
            }
        }
        arch_scene sc, sc2;
        arch_error err;
        arch_error_clear(&err);
        arch_status rc = codec_scene_from_text(text, n, &sc, &err);
        if (rc != ARCH_OK && rc != ARCH_EINVAL) {
            ++bad_rc;
            continue;
        }
        if (rc == ARCH_EINVAL) {
            if (!path_syntax_ok(err.field) || err.message[0] == '\0') {
                if (bad_field++ < 3)
                    fprintf(stderr, "mutation: field \"%s\" message \"%s\"\n", err.field, err.message);
            }
            continue;
        }
        ++accepted;
        char *c1 = codec_scene_canonical(&sc);
        if (decode(c1, &sc2, &err) == ARCH_OK) {
            char *c2 = codec_scene_canonical(&sc2);
            bad_canon += strcmp(c1, c2) != 0;
            free(c2);
            arch_scene_fini(&sc2);
        } else {
            ++bad_canon;
        }
        free(c1);
        arch_scene_fini(&sc);
    }
    CHECK_INT_EQ(bad_rc, 0);
    CHECK_INT_EQ(bad_field, 0);
    CHECK_INT_EQ(bad_canon, 0);
    CHECK(accepted > 20); /* the edits do not only produce garbage */
    for (size_t i = 0; i < 2; ++i) {
        arch_scene sc;
        arch_error err;
        CHECK_INT_EQ(decode(seeds[i], &sc, &err), ARCH_OK); /* the seeds themselves are valid */
        if (err.code != ARCH_OK)
            fprintf(stderr, "seed %zu: %s: %s\n", i, err.field, err.message);
        arch_scene_fini(&sc);
    }
    fprintf(stderr, "mutations: %d of 6000 accepted\n", accepted);
}

/* numerics.accuracy: presets fix six fields (each of them, changed, makes the scene custom, and
 * no other field is one); conflicts name the field; one set of values has one label and one
 * key. */
static void test_accuracy_presets(void)
{
    arch_scene a, b;
    arch_scene_init(&a); /* the scene's defaults are the default preset */
    CHECK_INT_EQ(arch_accuracy_of(&a), ARCH_ACCURACY_DEFAULT);
    arch_scene_fini(&a);
    arch_error err;
    char ka[65], kb[65];
    CHECK_INT_EQ(decode("{\"numerics\":{\"accuracy\":\"fast\"}}", &a, &err), ARCH_OK);
    arch_scene ref;
    arch_scene_init(&ref);
    arch_accuracy_apply(&ref, ARCH_ACCURACY_FAST);
    CHECK_INT_EQ(a.numerics.Q, ref.numerics.Q);
    CHECK_INT_EQ(a.numerics.head_nq, ref.numerics.head_nq);
    CHECK_NEAR(a.numerics.rtol, ref.numerics.rtol, 0.0);
    CHECK_INT_EQ(arch_accuracy_of(&a), ARCH_ACCURACY_FAST);
    /* the same values spelt out, without the label: same key */
    char text[256];
    snprintf(text, sizeof text,
             "{\"numerics\":{\"Q\":%zu,\"head_nf\":%zu,\"head_nq\":%zu,\"rtol\":%.17g,\"atol\":%.17g}}",
             ref.numerics.Q, ref.numerics.head_nf, ref.numerics.head_nq, ref.numerics.rtol,
             ref.numerics.atol);
    CHECK_INT_EQ(decode(text, &b, &err), ARCH_OK);
    CHECK_INT_EQ(codec_cache_key(&a, NULL, ka), ARCH_OK);
    CHECK_INT_EQ(codec_cache_key(&b, NULL, kb), ARCH_OK);
    CHECK_STR_EQ(ka, kb);
    arch_scene_fini(&b);
    /* a conflicting field next to a named preset is refused, naming the field */
    snprintf(text, sizeof text, "{\"numerics\":{\"accuracy\":\"fast\",\"head_nq\":%zu}}",
             ref.numerics.head_nq + 2);
    CHECK_INT_EQ(decode(text, &b, &err), ARCH_EINVAL);
    CHECK_STR_EQ(err.field, "numerics.head_nq");
    CHECK(strstr(err.message, "fast") != NULL);
    /* an equal one is accepted (a scene as used decodes back) */
    snprintf(text, sizeof text, "{\"numerics\":{\"accuracy\":\"fast\",\"Q\":%zu}}", ref.numerics.Q);
    CHECK_INT_EQ(decode(text, &b, &err), ARCH_OK);
    arch_scene_fini(&b);
    /* changing one field without a label makes the scene custom */
    CHECK_INT_EQ(decode("{\"numerics\":{\"Q\":140}}", &b, &err), ARCH_OK);
    CHECK_INT_EQ(arch_accuracy_of(&b), ARCH_ACCURACY_CUSTOM);
    json_t *j = codec_scene_to_json(&b);
    CHECK_STR_EQ(json_string_value(json_object_get(json_object_get(j, "numerics"), "accuracy")), "custom");
    json_decref(j);
    arch_scene_fini(&b);
    /* the six fields: each one off its preset value makes the scene custom */
    static const char *const fixed[] = {"numerics.Q",    "numerics.head_nf", "numerics.head_nq",
                                        "numerics.rtol", "numerics.atol",    "numerics.m_scale"};
    size_t n_fields = 0, n_controlled = 0;
    const arch_field *fields = arch_scene_fields(&n_fields);
    for (size_t i = 0; i < n_fields; ++i)
        n_controlled += (size_t)arch_accuracy_controls(fields[i].path);
    CHECK_INT_EQ(n_controlled, 6);
    for (size_t k = 0; k < 6; ++k) {
        CHECK(arch_accuracy_controls(fixed[k]));
        arch_scene c;
        arch_scene_init(&c);
        arch_accuracy_apply(&c, ARCH_ACCURACY_FAST);
        switch (k) {
        case 0: c.numerics.Q += 40; break; /* 60 would be the default preset */
        case 1: c.numerics.head_nf += 1; break;
        case 2: c.numerics.head_nq += 2; break;
        case 3: c.numerics.rtol *= 2; break;
        case 4: c.numerics.atol *= 2; break;
        default: c.numerics.m_scale = 0.5; break;
        }
        CHECK_INT_EQ(arch_accuracy_of(&c), ARCH_ACCURACY_CUSTOM);
        arch_scene_fini(&c);
    }
    /* custom keeps explicit values */
    CHECK_INT_EQ(decode("{\"numerics\":{\"accuracy\":\"custom\",\"Q\":60}}", &b, &err), ARCH_OK);
    CHECK_INT_EQ(b.numerics.Q, 60);
    arch_scene_fini(&b);
    arch_scene_fini(&a);
    arch_scene_fini(&ref);
}

int main(void)
{
    codec_global_init();
    test_accuracy_presets();
    test_format_real();
    test_dumps();
    test_defaults_round_trip();
    test_bad_scenes();
    test_canonical();
    test_cache_key();
    test_golden_key();
    test_override();
    test_result_round_trip();
    test_error_json();
    test_mutations();
    report_result_speed();
    return check_exit();
}
