/* sim.c — run driver (work in progress: the integrator lands in the next commits). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "arch.h"
#include "arch_int.h"

struct arch_sim {
    arch_scene scene;
};

arch_status arch_sim_create(const arch_scene *sc, arch_sim **out, arch_error *err)
{
    *out = NULL;
    arch_status rc = arch_scene_validate(sc, err);
    if (rc != ARCH_OK)
        return rc;
    if (err) {
        err->code = ARCH_EINTERNAL;
        snprintf(err->message, sizeof err->message, "integrator not yet built");
    }
    return ARCH_EINTERNAL;
}

void arch_sim_destroy(arch_sim *sim)
{
    if (!sim)
        return;
    arch_scene_fini(&sim->scene);
    free(sim);
}

arch_status arch_sim_run(arch_sim *sim, const arch_callbacks *cb, arch_result *res)
{
    (void)sim;
    (void)cb;
    res->status = ARCH_EINTERNAL;
    return ARCH_EINTERNAL;
}

void arch_result_init(arch_result *res)
{
    memset(res, 0, sizeof *res);
    arch_error_clear(&res->error);
}

void arch_result_fini(arch_result *res)
{
    if (!res)
        return;
    arch_samples *s = &res->samples;
    free(s->t);
    free(s->x0);
    free(s->y0);
    free(s->phi);
    free(s->theta);
    free(s->m);
    free(s->kappa);
    free(s->x);
    free(s->y);
    free(res->z_final);
    memset(res, 0, sizeof *res);
}

arch_status arch_run(const arch_scene *sc, const arch_callbacks *cb, arch_result *res)
{
    arch_sim *sim = NULL;
    arch_status rc = arch_sim_create(sc, &sim, &res->error);
    if (rc != ARCH_OK) {
        res->status = rc;
        return rc;
    }
    rc = arch_sim_run(sim, cb, res);
    arch_sim_destroy(sim);
    return rc;
}
