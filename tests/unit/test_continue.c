/*
 * test_continue.c — continuation (model.md 0 D7; docs/cache.md "Lineage and continuation"):
 * arch_scene_continue and codec_continue, without running the engine.
 *
 * Expected outcome: every check passes —
 *   - the child's initial theta and m are the parent's final state bit for bit, X0 = (0, 0),
 *     run.initial = user, initial.parent = the parent's key; the child differs from the parent
 *     only in the overridden field;
 *   - its cache key has the lineage "result:<parent key>": the same step from two different
 *     parents gives two keys, the same step from the same parent one key, and the key survives a
 *     round trip of the scene through JSON (the result file records the lineage);
 *   - the default scene has no initial object, so its canonical text and key are not touched;
 *   - a parent with another Q, another end piece or a passive law, a state of the wrong length,
 *     a parent that ended in a failure or has no state, and a malformed initial.parent are
 *     ARCH_EINVAL naming the field (numerics.Q, effects.end_piece, effects.active, z_final, from,
 *     initial.parent);
 *   - a path's step scene (codec_step_scene, what `archsim chain` and POST /v1/chains key by):
 *     the first step is the base with the overrides in order, a later one the continuation of
 *     its parent; a bad override names its field.
 */
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "codec.h"

/* A parent: scene with the given kappa_c (and Q), a synthetic final state, key, status ok. */
static void make_parent(codec_parent *p, double kappa_c, size_t Q, double salt)
{
    codec_parent_init(p);
    p->sc.params.kappa_c = kappa_c;
    if (Q != p->sc.numerics.Q) {
        p->sc.numerics.accuracy = ARCH_ACCURACY_CUSTOM;
        p->sc.numerics.Q = Q;
    }
    p->n = arch_scene_n_state(&p->sc);
    p->z = malloc(p->n * sizeof *p->z);
    for (size_t i = 0; i < p->n; ++i)
        p->z[i] = 0.1 + 0.37 * (double)i / 3.0 + salt; /* not short decimals: exact copy tested */
    CHECK(codec_cache_key(&p->sc, NULL, p->key) == ARCH_OK);
    snprintf(p->status, sizeof p->status, "ok");
}

static const char *const step3[] = {"params.kappa_c=3"};

static void test_copy_and_lineage(void)
{
    codec_parent a, b;
    make_parent(&a, 2.5, 60, 0.0);
    make_parent(&b, 3.5, 60, 0.01);
    arch_scene ca, ca2, cb;
    arch_error err;
    arch_error_clear(&err);
    CHECK(codec_continue(&a, NULL, step3, 1, &ca, &err) == ARCH_OK);
    CHECK(codec_continue(&a, NULL, step3, 1, &ca2, &err) == ARCH_OK);
    CHECK(codec_continue(&b, NULL, step3, 1, &cb, &err) == ARCH_OK);
    const size_t Q = ca.numerics.Q, P = arch_scene_n_m(&ca);
    CHECK_INT_EQ(ca.run.initial, ARCH_INITIAL_USER);
    CHECK_INT_EQ(ca.initial.n_theta, Q);
    CHECK_INT_EQ(ca.initial.n_m, P);
    CHECK(memcmp(ca.initial.theta, a.z + 2, Q * sizeof(double)) == 0);
    CHECK(memcmp(ca.initial.m, a.z + 2 + Q, P * sizeof(double)) == 0);
    CHECK(ca.initial.x0[0] == 0.0 && ca.initial.x0[1] == 0.0);
    CHECK_STR_EQ(ca.initial.parent, a.key);
    CHECK(ca.params.kappa_c == 3.0);
    /* Only the stepped field differs from the parent (besides the initial shape). */
    arch_scene strip;
    CHECK(arch_scene_copy(&strip, &ca) == ARCH_OK);
    arch_scene_fini(&strip);
    strip.run.initial = a.sc.run.initial;
    strip.params.kappa_c = a.sc.params.kappa_c;
    char *t1 = codec_scene_canonical(&strip), *t2 = codec_scene_canonical(&a.sc);
    CHECK_STR_EQ(t1, t2);
    free(t1);
    free(t2);

    char ka[65], ka2[65], kb[65], lineage[72], expect[72];
    CHECK(codec_cache_key(&ca, NULL, ka) == ARCH_OK);
    CHECK(codec_cache_key(&ca2, NULL, ka2) == ARCH_OK);
    CHECK(codec_cache_key(&cb, NULL, kb) == ARCH_OK);
    CHECK_STR_EQ(ka, ka2);
    CHECK(strcmp(ka, kb) != 0);
    CHECK(codec_scene_lineage(&ca, lineage) == ARCH_OK);
    snprintf(expect, sizeof expect, "result:%s", a.key);
    CHECK_STR_EQ(lineage, expect);
    /* The key is the one codec_cache_key gives with that lineage passed explicitly. */
    char explicit_key[65];
    CHECK(codec_cache_key(&ca, expect, explicit_key) == ARCH_OK);
    CHECK_STR_EQ(explicit_key, ka);
    /* Same arrays, other parent: another key (the lineage is in it, not just the shape). */
    arch_scene forged;
    CHECK(arch_scene_copy(&forged, &ca) == ARCH_OK);
    snprintf(forged.initial.parent, sizeof forged.initial.parent, "%s", b.key);
    char kf[65];
    CHECK(codec_cache_key(&forged, NULL, kf) == ARCH_OK);
    CHECK(strcmp(kf, ka) != 0);
    arch_scene_fini(&forged);
    /* Round trip through JSON keeps the parent and the key. */
    json_t *v = codec_scene_to_json(&ca);
    CHECK_STR_EQ(json_string_value(json_object_get(json_object_get(v, "initial"), "parent")),
                 a.key);
    arch_scene back;
    CHECK(codec_scene_from_json(v, &back, &err) == ARCH_OK);
    char kback[65];
    CHECK(codec_cache_key(&back, NULL, kback) == ARCH_OK);
    CHECK_STR_EQ(kback, ka);
    arch_scene_fini(&back);
    json_decref(v);
    /* A grandchild: its lineage is its own parent, the child. */
    codec_parent c;
    codec_parent_init(&c);
    arch_scene_fini(&c.sc);
    CHECK(arch_scene_copy(&c.sc, &ca) == ARCH_OK);
    c.n = a.n;
    c.z = malloc(c.n * sizeof *c.z);
    memcpy(c.z, b.z, c.n * sizeof *c.z);
    memcpy(c.key, ka, sizeof c.key);
    snprintf(c.status, sizeof c.status, "ok");
    arch_scene g;
    const char *const step35[] = {"params.kappa_c=3.5"};
    CHECK(codec_continue(&c, NULL, step35, 1, &g, &err) == ARCH_OK);
    CHECK_STR_EQ(g.initial.parent, ka);
    arch_scene_fini(&g);
    codec_parent_fini(&c);

    arch_scene_fini(&ca);
    arch_scene_fini(&ca2);
    arch_scene_fini(&cb);
    codec_parent_fini(&a);
    codec_parent_fini(&b);
}

static void test_default_untouched(void)
{
    arch_scene sc;
    arch_scene_init(&sc);
    char *text = codec_scene_canonical(&sc);
    CHECK(text && !strstr(text, "\"initial\":{"));
    CHECK(text && !strstr(text, "parent"));
    char lineage[72];
    CHECK(codec_scene_lineage(&sc, lineage) == ARCH_OK);
    CHECK_STR_EQ(lineage, "parabola");
    free(text);
    arch_scene_fini(&sc);
}

static void expect_refusal(const codec_parent *p, const char *const *sets, size_t n,
                           const char *field)
{
    arch_scene child;
    arch_error err;
    arch_error_clear(&err);
    CHECK_INT_EQ(codec_continue(p, NULL, sets, n, &child, &err), ARCH_EINVAL);
    CHECK_STR_EQ(err.field, field);
    if (strcmp(err.field, field) != 0)
        fprintf(stderr, "  message: %s\n", err.message);
}

static void test_refusals(void)
{
    codec_parent p;
    make_parent(&p, 2.5, 60, 0.0);
    const char *const q40[] = {"numerics.accuracy=custom", "numerics.Q=40"};
    expect_refusal(&p, q40, 2, "numerics.Q");
    const char *const fast[] = {"numerics.accuracy=fast"}; /* a preset with another Q */
    arch_scene probe;
    arch_scene_init(&probe);
    arch_accuracy_apply(&probe, ARCH_ACCURACY_FAST);
    if (probe.numerics.Q != p.sc.numerics.Q)
        expect_refusal(&p, fast, 1, "numerics.Q");
    arch_scene_fini(&probe);
    const char *const endp[] = {"effects.end_piece=false"};
    expect_refusal(&p, endp, 1, "effects.end_piece");
    const char *const ell[] = {"params.ell=0.5"};
    expect_refusal(&p, ell, 1, "params.ell");
    const char *const passive[] = {"effects.active=passive"};
    expect_refusal(&p, passive, 1, "effects.active");
    /* A step that keeps the size is fine: the head, the stiffness, M. */
    const char *const ok[] = {"params.M=1300", "effects.head=none"};
    arch_scene child;
    arch_error err;
    CHECK(codec_continue(&p, NULL, ok, 2, &child, &err) == ARCH_OK);
    arch_scene_fini(&child);
    /* A bad override names its own field. */
    const char *const bad[] = {"params.kappa_c=-1"};
    expect_refusal(&p, bad, 1, "params.kappa_c");
    /* The state's length. */
    p.n -= 1;
    expect_refusal(&p, step3, 1, "z_final");
    p.n += 1;
    /* A parent that ended in a failure, or without a state. */
    snprintf(p.status, sizeof p.status, "self_contact");
    expect_refusal(&p, step3, 1, "from");
    snprintf(p.status, sizeof p.status, "wall_budget");
    expect_refusal(&p, step3, 1, "from");
    snprintf(p.status, sizeof p.status, "ok");
    double *z = p.z;
    p.z = NULL;
    expect_refusal(&p, step3, 1, "from");
    p.z = z;
    codec_parent_fini(&p);

    /* initial.parent in a scene: 64 lower-case hex digits, and only with run.initial user. */
    static const char *const scenes[] = {
        "{\"run\":{\"initial\":\"user\"},\"numerics\":{\"accuracy\":\"custom\",\"Q\":20},"
        "\"initial\":{\"theta\":[0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0],\"parent\":\"ABC\"}}",
        "{\"initial\":{\"parent\":\"" "0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef"
        "\"}}",
        "{\"initial\":{\"parent\":7}}",
    };
    for (size_t i = 0; i < sizeof scenes / sizeof scenes[0]; ++i) {
        arch_scene sc;
        arch_error_clear(&err);
        CHECK_INT_EQ(codec_scene_from_text(scenes[i], strlen(scenes[i]), &sc, &err), ARCH_EINVAL);
        CHECK_STR_EQ(err.field, "initial.parent");
    }
}

static void test_stored_parent(void)
{
    codec_parent p;
    codec_parent_init(&p);
    arch_scene sc;
    arch_scene_init(&sc);
    char *scene = codec_scene_canonical(&sc);
    size_t n = arch_scene_n_state(&sc);
    char *state = malloc(32 * n + 2);
    size_t used = 0;
    state[used++] = '[';
    for (size_t i = 0; i < n; ++i)
        used += (size_t)sprintf(state + used, "%s%.17g", i ? "," : "", 0.25 + 1e-3 * (double)i);
    state[used++] = ']';
    state[used] = '\0';
    const char *key = "0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef";
    arch_error err;
    CHECK(codec_parent_from_stored(key, scene, "ok", state, &p, &err) == ARCH_OK);
    CHECK_INT_EQ(p.n, n);
    CHECK(p.z && p.z[3] == 0.25 + 3e-3);
    arch_scene child;
    CHECK(codec_continue(&p, NULL, step3, 1, &child, &err) == ARCH_OK);
    CHECK_STR_EQ(child.initial.parent, key);
    arch_scene_fini(&child);
    /* No final state stored: refused when continued. */
    CHECK(codec_parent_from_stored(key, scene, "ok", NULL, &p, &err) == ARCH_OK);
    expect_refusal(&p, step3, 1, "from");
    codec_parent_fini(&p);
    free(state);
    free(scene);
    arch_scene_fini(&sc);
}

static void test_step_scene(void)
{
    json_t *base = json_pack("{s:{s:f},s:{s:s,s:i}}", "params", "M", 1300.0, "numerics",
                             "accuracy", "custom", "Q", 40);
    const char *const sets[] = {"params.kappa_c=2.5", "params.kappa_c=3.5", "params.S=14"};
    arch_scene first, want, child, again;
    arch_error err;
    CHECK_INT_EQ(codec_step_scene(NULL, base, sets, 3, &first, &err), ARCH_OK);
    CHECK(first.params.kappa_c == 3.5 && first.params.S == 14.0 && first.params.M == 1300.0);
    CHECK_INT_EQ(first.numerics.Q, 40);
    CHECK_INT_EQ(first.run.initial, ARCH_INITIAL_PARABOLA);
    json_t *by_hand = json_pack("{s:{s:f,s:f,s:f},s:{s:s,s:i}}", "params", "M", 1300.0,
                                "kappa_c", 3.5, "S", 14.0, "numerics", "accuracy", "custom", "Q",
                                40);
    CHECK_INT_EQ(codec_scene_from_json(by_hand, &want, &err), ARCH_OK);
    char k1[65], k2[65];
    CHECK(codec_cache_key(&first, NULL, k1) == ARCH_OK && codec_cache_key(&want, NULL, k2) == 0);
    CHECK_STR_EQ(k1, k2);
    /* The base is borrowed, not changed. */
    CHECK(json_object_get(json_object_get(base, "params"), "kappa_c") == NULL);
    /* A later step continues its parent. */
    codec_parent p;
    make_parent(&p, 3.5, 40, 0.0);
    CHECK_INT_EQ(codec_step_scene(&p, base, step3, 1, &child, &err), ARCH_OK);
    CHECK_INT_EQ(codec_continue(&p, base, step3, 1, &again, &err), ARCH_OK);
    CHECK(codec_cache_key(&child, NULL, k1) == ARCH_OK && codec_cache_key(&again, NULL, k2) == 0);
    CHECK_STR_EQ(k1, k2);
    CHECK_STR_EQ(child.initial.parent, p.key);
    arch_scene bad;
    const char *const wrong[] = {"params.kappa_c=2", "params.nope=1"};
    CHECK_INT_EQ(codec_step_scene(NULL, base, wrong, 2, &bad, &err), ARCH_EINVAL);
    CHECK_STR_EQ(err.field, "params.nope");
    CHECK_INT_EQ(codec_step_scene(NULL, NULL, NULL, 0, &bad, &err), ARCH_EINVAL);
    arch_scene_fini(&again);
    arch_scene_fini(&child);
    arch_scene_fini(&want);
    arch_scene_fini(&first);
    codec_parent_fini(&p);
    json_decref(by_hand);
    json_decref(base);
}

int main(void)
{
    codec_global_init();
    test_copy_and_lineage();
    test_default_untouched();
    test_refusals();
    test_stored_parent();
    test_step_scene();
    return check_exit();
}
