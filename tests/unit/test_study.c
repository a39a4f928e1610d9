/*
 * test_study.c — unit tests of src/study (the accuracy study as a library):
 *   - spec decoding: defaults (the CLI's ladders; the quick set), every documented error with
 *     its JSON path (unknown keys, wrong types, out-of-range counts and reals, too many rungs,
 *     scene errors under "scene.");
 *   - the canonical text and key: independent of spelling, key order and spelt-out defaults,
 *     quick: true equal to the quick set spelt out, changed by any value, and stable under
 *     decode(to_json(spec));
 *   - the plan: the distinct runs and their order, labels and keys (the wall budget out of the
 *     key but in the run's scene), shared runs, the eps ladder's own reference, faults naming
 *     the spec member (a Q that is not a multiple of 20, an odd reference head_nq, t_end out of
 *     range);
 *   - the analysis with runs that have no result and runs without a beat: no crash, NaN errors,
 *     "-" in the table, empty CSV cells, null in JSON, a row for every rung.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "codec.h"
#include "study.h"

static json_t *parse(const char *text)
{
    json_error_t e;
    json_t *v = json_loads(text, 0, &e);
    if (!v)
        fprintf(stderr, "bad test JSON: %s: %s\n", text, e.text);
    return v;
}

/* Decode text; returns the status, err filled; sp finalised unless ARCH_OK. */
static arch_status decode(const char *text, study_spec *sp, arch_error *err)
{
    json_t *v = parse(text);
    arch_error_clear(err);
    arch_status rc = study_spec_from_json(v, sp, err);
    json_decref(v);
    return rc;
}

static void expect_error(const char *text, const char *field)
{
    study_spec sp;
    arch_error err;
    arch_status rc = decode(text, &sp, &err);
    if (rc == ARCH_OK || strcmp(err.field, field) != 0)
        fprintf(stderr, "case %s: rc %d field '%s' message '%s'\n", text, (int)rc, err.field,
                err.message);
    CHECK_INT_EQ(rc, ARCH_EINVAL);
    CHECK_STR_EQ(err.field, field);
    CHECK(strstr(err.message, field) != NULL); /* the message names the path */
    if (rc == ARCH_OK)
        study_spec_fini(&sp);
}

static void key_of(const char *text, char out[65])
{
    study_spec sp;
    arch_error err;
    out[0] = '\0';
    if (decode(text, &sp, &err) != ARCH_OK) {
        fprintf(stderr, "key_of %s: %s\n", text, err.message);
        CHECK(0);
        return;
    }
    CHECK_INT_EQ(study_spec_key(&sp, out), ARCH_OK);
    study_spec_fini(&sp);
}

static void test_defaults(void)
{
    study_spec sp;
    arch_error err;
    CHECK_INT_EQ(decode("{}", &sp, &err), ARCH_OK);
    CHECK_INT_EQ(sp.n_ladder[STUDY_KNOB_Q], 5);
    CHECK_NEAR(sp.ladder[STUDY_KNOB_Q][4], 120, 0);
    CHECK_INT_EQ(sp.n_ladder[STUDY_KNOB_HEAD], 3);
    CHECK_INT_EQ(sp.ladder_nq[2], 16);
    CHECK_INT_EQ(sp.ref_q, 160);
    CHECK_INT_EQ(sp.ref_nq, 24);
    CHECK_NEAR(sp.ref_rtol, 1e-8, 0);
    CHECK_NEAR(sp.t_end, 300, 0);
    CHECK_NEAR(sp.wall_budget, 0, 0);
    study_spec_fini(&sp);
    CHECK_INT_EQ(decode("{\"quick\":true,\"ladders\":{\"eps\":[]},\"t_end\":2.385}", &sp, &err),
                 ARCH_OK);
    CHECK_INT_EQ(sp.n_ladder[STUDY_KNOB_Q], 2);
    CHECK_INT_EQ(sp.n_ladder[STUDY_KNOB_EPS], 0);
    CHECK_INT_EQ(sp.ref_q, 60);
    CHECK_NEAR(sp.t_end, 2.385, 0);
    arch_scene base;
    CHECK_INT_EQ(study_spec_base(&sp, &base), ARCH_OK);
    CHECK_INT_EQ(base.numerics.Q, 20);
    CHECK_INT_EQ(base.numerics.head_nq, 6);
    CHECK_NEAR(base.run.t_end, 2.385, 0);
    arch_scene_fini(&base);
    study_spec_fini(&sp);
}

static void test_decode_errors(void)
{
    expect_error("[]", "");
    expect_error("{\"bogus\":1}", "bogus");
    expect_error("{\"quick\":\"yes\"}", "quick");
    expect_error("{\"t_end\":0}", "t_end");
    expect_error("{\"t_end\":\"long\"}", "t_end");
    expect_error("{\"wall_budget\":-0.5}", "wall_budget");
    /* The base scene the spec makes is a valid scene, so that its canonical text decodes again
     * (issue 23 item 6: t_end 200000 was accepted, its canonical text refused). */
    expect_error("{\"quick\":true,\"t_end\":200000}", "t_end");
    expect_error("{\"t_end\":200000}", "t_end");
    expect_error("{\"t_end\":0.05,\"scene\":{\"run\":{\"output_dt\":0.1}}}", "scene.run.output_dt");
    expect_error("{\"scene\":{\"params\":{\"S\":-2.5}}}", "scene.params.S");
    expect_error("{\"scene\":{\"nonsense\":{}}}", "scene.nonsense");
    expect_error("{\"scene\":7}", "scene");
    expect_error("{\"ladders\":[20]}", "ladders");
    expect_error("{\"ladders\":{\"q\":[20]}}", "ladders.q");
    expect_error("{\"ladders\":{\"Q\":20}}", "ladders.Q");
    expect_error("{\"ladders\":{\"Q\":[20,0]}}", "ladders.Q[1]");
    expect_error("{\"ladders\":{\"Q\":[20,2000000]}}", "ladders.Q[1]");
    expect_error("{\"ladders\":{\"Q\":[\"20\"]}}", "ladders.Q[0]");
    expect_error("{\"ladders\":{\"Q\":[1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,17]}}", "ladders.Q");
    expect_error("{\"ladders\":{\"head\":[\"2:6\"]}}", "ladders.head[0]");
    expect_error("{\"ladders\":{\"head\":[{\"head_nf\":2,\"head_nq\":6,\"x\":1}]}}",
                 "ladders.head[0].x");
    expect_error("{\"ladders\":{\"head\":[{\"head_nq\":6}]}}", "ladders.head[0].head_nf");
    expect_error("{\"ladders\":{\"eps\":[0.01,null]}}", "ladders.eps[1]");
    expect_error("{\"ladders\":{\"rtol\":[-1e-3]}}", "ladders.rtol[0]");
    expect_error("{\"reference\":{\"Q\":12.5}}", "reference.Q");
    expect_error("{\"reference\":{\"head_nf\":0}}", "reference.head_nf");
    expect_error("{\"reference\":{\"rtol\":\"1e-8\"}}", "reference.rtol");
    expect_error("{\"reference\":{\"eps\":0.01}}", "reference.eps");
}

static void test_canonical(void)
{
    char a[65], b[65], c[65], d[65];
    key_of("{\"scene\":{\"params\":{\"S\":14.385}},\"ladders\":{\"rtol\":[1e-3,1e-4]},"
           "\"t_end\":2.5}",
           a);
    key_of("{\"t_end\":25e-1,\"ladders\":{\"rtol\":[0.001,0.00010]},\"scene\":{\"params\":"
           "{\"S\":14.3850,\"rho\":36.4}},\"wall_budget\":0,\"quick\":false,\"reference\":"
           "{\"Q\":160}}",
           b);
    CHECK_STR_EQ(a, b);
    CHECK_INT_EQ(strlen(a), 64);
    key_of("{\"scene\":{\"params\":{\"S\":14.385}},\"ladders\":{\"rtol\":[1e-3,1e-5]},"
           "\"t_end\":2.5}",
           c);
    CHECK(strcmp(a, c) != 0);
    key_of("{\"scene\":{\"params\":{\"S\":14.385}},\"ladders\":{\"rtol\":[1e-3,1e-4]},"
           "\"t_end\":2.5,\"wall_budget\":60}",
           d);
    CHECK(strcmp(a, d) != 0); /* the study records its budget, though its runs' keys do not */
    /* quick: true is the quick set spelt out. */
    key_of("{\"quick\":true}", a);
    key_of("{\"scene\":{\"numerics\":{\"Q\":20,\"head_nf\":2,\"head_nq\":6}},\"t_end\":40,"
           "\"ladders\":{\"Q\":[20,40],\"head\":[{\"head_nf\":2,\"head_nq\":6}],"
           "\"eps\":[0.02,0.01],\"rtol\":[0.001,0.0001]},\"reference\":{\"Q\":60,\"head_nf\":4,"
           "\"head_nq\":10,\"rtol\":1e-5}}",
           b);
    CHECK_STR_EQ(a, b);
    /* decode(to_json(spec)) has the same canonical text. */
    study_spec sp, sp2;
    arch_error err;
    CHECK_INT_EQ(decode("{\"quick\":true,\"wall_budget\":12.5,\"scene\":{\"params\":"
                        "{\"kappa_c\":2.25}}}",
                        &sp, &err),
                 ARCH_OK);
    json_t *j = study_spec_to_json(&sp);
    CHECK(j != NULL);
    CHECK_INT_EQ(study_spec_from_json(j, &sp2, &err), ARCH_OK);
    json_decref(j);
    char *t1 = study_spec_canonical(&sp), *t2 = study_spec_canonical(&sp2);
    CHECK(t1 && t2 && strcmp(t1, t2) == 0);
    CHECK(t1 && strstr(t1, "\"wall_budget\":12.5") != NULL);
    CHECK(t1 && strchr(t1, ' ') == NULL);
    free(t1);
    free(t2);
    study_spec_fini(&sp);
    study_spec_fini(&sp2);
}

static size_t run_index(const study *st, const char *label)
{
    for (size_t i = 0; i < st->n_runs; ++i)
        if (strcmp(st->runs[i].label, label) == 0)
            return i;
    return STUDY_MAX_RUNS;
}

static void test_plan(void)
{
    study_spec sp;
    arch_error err;
    /* The scene's own values (Q 20, head 2:6, eps 0.01, rtol 1e-3) are one run in four ladders,
     * named after the first rung that asked for it: the eps ladder's reference. */
    CHECK_INT_EQ(decode("{\"quick\":true,\"wall_budget\":30}", &sp, &err), ARCH_OK);
    study *st = NULL;
    study_fault fault;
    CHECK_INT_EQ(study_create(&sp, &st, &fault), ARCH_OK);
    if (!st) {
        study_spec_fini(&sp);
        return;
    }
    CHECK_INT_EQ(st->n_runs, 5); /* reference, eps=0.01 (the scene), Q=40, eps=0.02, rtol=1e-4 */
    CHECK_INT_EQ(st->n_rungs, 7);
    CHECK_STR_EQ(st->runs[0].label, "reference");
    CHECK_INT_EQ(st->ref_run, 0);
    CHECK_STR_EQ(st->runs[1].label, "eps=0.01");
    CHECK_INT_EQ(st->runs[0].sc.numerics.Q, 60);
    CHECK_INT_EQ(st->runs[0].sc.numerics.head_nq, 10);
    CHECK_NEAR(st->runs[0].sc.numerics.atol, 1e-7, 0);
    size_t q20 = run_index(st, "eps=0.01");
    CHECK_INT_EQ(run_index(st, "Q=20"), STUDY_MAX_RUNS);
    CHECK_INT_EQ(st->rungs[0].run, q20);
    CHECK(q20 < st->n_runs);
    if (q20 < st->n_runs) {
        /* The budget is in the scene that runs, not in the key. */
        CHECK_NEAR(st->runs[q20].sc.run.wall_budget, 30, 0);
        CHECK_NEAR(st->runs[q20].sc.run.t_end, 40, 0);
        arch_scene keyed;
        char key[65];
        CHECK_INT_EQ(arch_scene_copy(&keyed, &st->runs[q20].sc), ARCH_OK);
        keyed.run.wall_budget = 0.0;
        CHECK_INT_EQ(codec_cache_key(&keyed, NULL, key), ARCH_OK);
        arch_scene_fini(&keyed);
        CHECK_STR_EQ(st->runs[q20].key, key);
        /* The Q = 20, head 2:6 and rtol 1e-3 rungs use that run. */
        CHECK_INT_EQ(st->rungs[2].knob, STUDY_KNOB_HEAD);
        CHECK_INT_EQ(st->rungs[2].run, q20);
        CHECK_INT_EQ(st->rungs[5].knob, STUDY_KNOB_RTOL);
        CHECK_STR_EQ(st->rungs[5].label, "0.001");
        CHECK_INT_EQ(st->rungs[5].run, q20);
    }
    /* The eps ladder: its smallest rung is its reference. */
    CHECK_INT_EQ(st->rungs[3].knob, STUDY_KNOB_EPS);
    CHECK_STR_EQ(st->rungs[4].label, "0.01");
    CHECK(st->rungs[4].is_ref);
    CHECK_INT_EQ(st->rungs[3].ref, st->rungs[4].run);
    CHECK_INT_EQ(st->rungs[0].ref, st->ref_run);
    for (size_t i = 0; i < st->n_runs; ++i)
        for (size_t k = i + 1; k < st->n_runs; ++k)
            CHECK(strcmp(st->runs[i].key, st->runs[k].key) != 0);
    study_destroy(st);
    study_spec_fini(&sp);

    struct {
        const char *spec, *path, *label;
    } faults[] = {
        {"{\"quick\":true,\"ladders\":{\"Q\":[20,30]}}", "ladders.Q[1]", "Q=30"},
        {"{\"quick\":true,\"reference\":{\"head_nq\":7}}", "reference.head_nq", "reference"},
        {"{\"quick\":true,\"ladders\":{\"head\":[{\"head_nf\":2,\"head_nq\":6},"
         "{\"head_nf\":3,\"head_nq\":9}]}}",
         "ladders.head[1]", "head=3:9"},
    };
    for (size_t i = 0; i < sizeof faults / sizeof faults[0]; ++i) {
        CHECK_INT_EQ(decode(faults[i].spec, &sp, &err), ARCH_OK);
        CHECK_INT_EQ(study_create(&sp, &st, &fault), ARCH_EINVAL);
        CHECK(st == NULL);
        CHECK_INT_EQ(fault.kind, STUDY_FAULT_SCENE);
        CHECK_STR_EQ(fault.path, faults[i].path);
        CHECK_STR_EQ(fault.label, faults[i].label);
        CHECK(fault.err.field[0] != '\0');
        study_spec_fini(&sp);
    }
}

static size_t count_char(const char *s, char c)
{
    size_t n = 0;
    for (; s && *s; ++s)
        n += *s == c;
    return n;
}

static void test_analysis_without_data(void)
{
    study_spec sp;
    arch_error err;
    CHECK_INT_EQ(decode("{\"quick\":true}", &sp, &err), ARCH_OK);
    study *st = NULL;
    CHECK_INT_EQ(study_create(&sp, &st, NULL), ARCH_OK);
    study_spec_fini(&sp);
    if (!st)
        return;
    /* The reference has a result without a beat (NaN metrics); the others none at all. */
    arch_result res;
    arch_result_init(&res);
    res.t_final = 0.25;
    res.cost.steps = 117;
    study_run_take_result(&st->runs[st->ref_run], &res);
    CHECK(st->runs[st->ref_run].loaded);
    CHECK_STR_EQ(st->runs[st->ref_run].status, "ok");
    CHECK(isnan(st->runs[st->ref_run].wall_per_beat));
    for (size_t i = 0; i < st->n_runs; ++i)
        if (i != st->ref_run)
            study_run_set_missing(&st->runs[i], "canceled");
    study_analyse(st);
    for (size_t i = 0; i < st->n_rungs; ++i) {
        const study_rung *g = &st->rungs[i];
        for (int e = 0; e < STUDY_ERR_COUNT; ++e)
            if (!g->is_ref)
                CHECK(isnan(g->err[e]));
    }
    CHECK(st->orders[STUDY_KNOB_Q][STUDY_ERR_FREQ].used < 2);
    char *table = study_table_text(st), *acc = study_accuracy_csv(st),
         *orders = study_orders_csv(st), *svg = study_svg(st);
    CHECK(table && strstr(table, "canceled") != NULL);
    CHECK(table && strstr(table, "fewer than 2 rungs") != NULL);
    CHECK_INT_EQ(count_char(acc, '\n'), 1 + st->n_rungs * STUDY_ERR_COUNT);
    CHECK(acc && strstr(acc, ",canceled,") != NULL);
    CHECK_INT_EQ(count_char(orders, '\n'), 1 + STUDY_KNOB_COUNT * STUDY_ERR_MAIN);
    CHECK(svg && strstr(svg, "no data") != NULL && strstr(svg, "</svg>\n") != NULL);
    json_t *rep = study_report_json(st);
    CHECK(rep != NULL);
    const json_t *rows = json_object_get(rep, "rows");
    CHECK_INT_EQ(json_array_size(rows), st->n_rungs);
    const json_t *row0 = json_array_get(rows, 0);
    CHECK_STR_EQ(json_string_value(json_object_get(row0, "status")), "canceled");
    CHECK(json_is_null(json_object_get(json_object_get(row0, "errors"), "frequency")));
    CHECK(json_is_null(json_object_get(json_object_get(row0, "cost"), "steps")));
    CHECK(json_is_null(json_object_get(json_object_get(rep, "reference"), "frequency")));
    CHECK_INT_EQ(json_array_size(json_object_get(rep, "orders")), 16);
    char *text = codec_dumps(rep, 0, 1);
    CHECK(text && strstr(text, "nan") == NULL);
    free(text);
    json_decref(rep);
    free(table);
    free(acc);
    free(orders);
    free(svg);
    study_destroy(st);
    study_destroy(NULL);
}

int main(void)
{
    codec_global_init();
    test_defaults();
    test_decode_errors();
    test_canonical();
    test_plan();
    test_analysis_without_data();
    return check_exit();
}
