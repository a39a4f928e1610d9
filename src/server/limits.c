/*
 * limits.c — what one submitted scene may cost the daemon (srv_scene_check_limits, contract in
 * srv.h; the figures are in docs/service.md, "Limits").
 *
 * DESIGN
 *   Every scene field is range-checked by the engine, but not their product: a run's stored
 *   samples grow with t_end / output_dt times the state size, its work with the number of
 *   hydrodynamic points squared times t_end. Both are bounded here before the job is queued,
 *   against the worst case (a run that never becomes periodic runs to t_end), so a refused
 *   scene is a 400 naming the field to change and the limit, never a months-long job or a
 *   result row SQLite cannot store. What the estimate cannot see (how many steps CVODE takes)
 *   is bounded at run time by the daemon's wall budget (--job-wall-max), applied by the worker.
 */
#include <math.h>
#include <stdio.h>

#include "srv.h"

double srv_scene_samples(const arch_scene *sc)
{
    return floor(sc->run.t_end / sc->run.output_dt * (1.0 + 1e-12)) + 1.0;
}

double srv_scene_values(const arch_scene *sc)
{
    return srv_scene_samples(sc) * (double)arch_sample_width(sc->numerics.Q);
}

double srv_scene_work(const arch_scene *sc)
{
    const double nf = (double)sc->numerics.head_nf;
    const double points = (double)sc->numerics.Q + 6.0 * nf * nf; /* flagellum + head forces */
    return points * points * sc->run.t_end;
}

int srv_scene_check_limits(const arch_scene *sc, const srv_config *cfg, const char *prefix,
                           srv_reply *reply)
{
    char field[96];
    const double values = srv_scene_values(sc);
    const double bytes = values * SRV_RESULT_BYTES_PER_VALUE;
    if (bytes > (double)cfg->result_max) {
        snprintf(field, sizeof field, "%srun.output_dt", prefix);
        srv_reply_error(reply, SRV_E_BAD_REQUEST, field,
                        "the run would store %.0f samples of %zu values (up to %.0f bytes as "
                        "JSON), more than the daemon's result limit of %zu bytes "
                        "(--result-max): raise run.output_dt, or lower run.t_end or numerics.Q",
                        srv_scene_samples(sc), arch_sample_width(sc->numerics.Q), bytes,
                        cfg->result_max);
        return -1;
    }
    const double work = srv_scene_work(sc);
    if (work > cfg->work_max) {
        snprintf(field, sizeof field, "%srun.t_end", prefix);
        srv_reply_error(reply, SRV_E_BAD_REQUEST, field,
                        "the run's work estimate (Q + 6 head_nf^2)^2 t_end = %.3g is more than "
                        "the daemon's limit of %.3g (--work-max): lower run.t_end, numerics.Q "
                        "or numerics.head_nf",
                        work, cfg->work_max);
        return -1;
    }
    return 0;
}

double srv_job_wall_budget(double scene_budget, const srv_config *cfg)
{
    if (cfg->job_wall_max <= 0)
        return scene_budget;
    return scene_budget > 0 && scene_budget < cfg->job_wall_max ? scene_budget : cfg->job_wall_max;
}
