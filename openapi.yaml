openapi: 3.1.0
info:
  title: archsimd
  version: 0.1.0
  summary: Simulation daemon for the ARCH sperm-flagellum model, with a shared result cache.
  description: |
    archsimd accepts scenes (what to simulate and how accurately), runs them on a bounded
    worker pool, and keeps every result in a SQLite cache keyed by a hash of the canonical
    scene text, the engine's model version and the initial-condition lineage
    (docs/cache.md). Jobs follow the GA4GH TES states QUEUED, RUNNING, COMPLETE,
    NUMERICAL_ERROR, SYSTEM_ERROR and CANCELED. The queue lives in the database: a restart
    (or a crash) loses no accepted job, and one daemon serves one database.

    Every error has one shape, `{"error": {"code", "message", "field"}}`. `field` names what
    was wrong: a JSON path into the scene (`params.S`, `numerics.Q`), `body` for a body that is
    not valid JSON, or the name of the query parameter, path parameter (`id`, `key`, `name`)
    or header (`Content-Type`, `Accept`, `Authorization`). Bad input is always a 4xx.

    Outside the operations below: a path that does not exist is `404` (field `path`); a known
    path with a method it does not support is `405` with an `Allow` header (field `method`).
    HEAD is accepted wherever GET is.

    Before any operation, every request head is checked (docs/service.md, "Limits"), and a
    request that fails is answered with the same error shape on any path: `400` for a malformed
    request line or header line, `%00` in the path (field `path`) or a query value (field
    `query`), more than 16 query parameters (field `query`), two different `Content-Length`
    values or one that is not a decimal number (field `Content-Length`); `408` for a head not
    complete within `--header-timeout` of the connect or a body not complete within
    `--body-timeout` (code `request_timeout`); `411` for any `Transfer-Encoding` (bodies come
    with a `Content-Length`); `413` for a `Content-Length` above `--body-max`; `414` for a
    target longer than 4096 bytes; `431` for a head larger than 16384 bytes or with more than 64
    header lines; `429` (code `too_many_connections`) when `--conn-per-ip` connections are open
    from the client's address and `503` when `--conn-max` are open in all or `--body-budget`
    bytes of request bodies are in flight; `505` for an HTTP version other than 1.0 and 1.1.
    Every response closes its connection (`Connection: close`).

    When the daemon runs with `--token-file`, every operation except `GET /v1/health` and the
    dashboard's files (`GET /`, `/dashboard.js`, `/dashboard.css`, `/favicon.svg`) needs
    `Authorization: Bearer <token>`. Every response carries `X-Content-Type-Options: nosniff`.
  license:
    name: MIT
    identifier: MIT
servers:
  - url: http://127.0.0.1:8080
    description: The default bind address (`--listen` changes it).
security:
  - {}
  - bearer: []
tags:
  - name: jobs
    description: Submit, follow and cancel simulations.
  - name: results
    description: The shared result cache.
  - name: studies
    description: Accuracy studies (docs/accuracy.md) run as sets of ordinary jobs.
  - name: sweeps
    description: Parameter sweeps (docs/service.md) — a scene over a grid or a list of field values, each tuple an ordinary cached job.
  - name: chains
    description: Continuation chains (docs/service.md, docs/cache.md) — parameter steps run in order, each from the previous final state.
  - name: fits
    description: Fitting a tracked cell's mean |κ| profile against the cache, refined by ordinary jobs (docs/fit.md).
  - name: service
    description: Health, version, the scene's fields and metrics.
  - name: dashboard
    description: The web page served at `/` (docs/dashboard.md) and its assets, compiled into archsimd.
paths:
  /v1/health:
    get:
      operationId: getHealth
      tags: [service]
      summary: Liveness and queue figures
      security:
        - {}
      responses:
        '200':
          description: The daemon answers and its database is readable.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Health'
        '400':
          $ref: '#/components/responses/BadRequest'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/version:
    get:
      operationId: getVersion
      tags: [service]
      summary: Engine, model and build versions
      responses:
        '200':
          description: Versions.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Version'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '400':
          $ref: '#/components/responses/BadRequest'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/fields:
    get:
      operationId: getFields
      tags: [service]
      summary: The scene's fields with defaults, ranges, units and meaning
      description: |
        The engine's field table (what `archsim fields` prints and docs/scene.md lists), in its
        order: every scalar scene field with its type, the default a scene that leaves it out
        gets (as `GET /v1/results/{key}` would show it in the scene as used), its valid range
        (`min`, `max`, `min_open` for real and count fields) or its names (`values`, enum
        fields), its unit and one sentence of meaning. The dashboard's form is made from it.
        Takes no query parameters.
      responses:
        '200':
          description: The field table.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Fields'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '400':
          $ref: '#/components/responses/BadRequest'
        default:
          $ref: '#/components/responses/Unexpected'
  /metrics:
    get:
      operationId: getMetrics
      tags: [service]
      summary: Prometheus metrics
      description: |
        Text exposition format 0.0.4: `archsim_jobs{state}` (gauge, from the database),
        `archsim_queue_length`, `archsim_results_cached`, `archsim_workers`,
        `archsim_workers_busy`, `archsim_cache_hits_total`, `archsim_cache_misses_total`,
        `archsim_jobs_deduplicated_total`, `archsim_cache_hit_ratio`,
        `archsim_jobs_finished_total{state}`, the histogram `archsim_job_wall_seconds`,
        `archsim_http_requests_total` and `archsim_http_errors_total`.
      responses:
        '200':
          description: Metrics.
          content:
            text/plain:
              schema:
                type: string
        '401':
          $ref: '#/components/responses/Unauthorized'
        '400':
          $ref: '#/components/responses/BadRequest'
        default:
          $ref: '#/components/responses/Unexpected'
  /:
    get:
      operationId: getDashboard
      tags: [dashboard]
      summary: The dashboard page
      description: |
        The dashboard (docs/dashboard.md): the job, chain and study lists with live progress,
        a form that submits a scene to `POST /v1/jobs`, the result pages with metrics and plots.
        Its API calls carry the token the user types into it.
        Needs no token (it carries no data); sent with `Content-Security-Policy: default-src 'none';
        script-src 'self'; style-src 'self'; img-src 'self' blob:; connect-src 'self';
        form-action 'none'; base-uri 'none'; frame-ancestors 'none'`.
      security:
        - {}
      responses:
        '200':
          description: The file, with `Content-Security-Policy`, `X-Content-Type-Options` and `Cache-Control` headers.
          content:
            text/html:
              schema:
                type: string
        '400':
          $ref: '#/components/responses/BadRequest'
        default:
          $ref: '#/components/responses/Unexpected'
  /dashboard.js:
    get:
      operationId: getDashboardScript
      tags: [dashboard]
      summary: The dashboard's script
      description: |
        The page's only script.
        Needs no token (it carries no data); sent with `Content-Security-Policy: default-src 'none';
        script-src 'self'; style-src 'self'; img-src 'self' blob:; connect-src 'self';
        form-action 'none'; base-uri 'none'; frame-ancestors 'none'`.
      security:
        - {}
      responses:
        '200':
          description: The file, with `Content-Security-Policy`, `X-Content-Type-Options` and `Cache-Control` headers.
          content:
            text/javascript:
              schema:
                type: string
        '400':
          $ref: '#/components/responses/BadRequest'
        default:
          $ref: '#/components/responses/Unexpected'
  /dashboard.css:
    get:
      operationId: getDashboardStyle
      tags: [dashboard]
      summary: The dashboard's style sheet
      description: |
        The page's only style sheet.
        Needs no token (it carries no data); sent with `Content-Security-Policy: default-src 'none';
        script-src 'self'; style-src 'self'; img-src 'self' blob:; connect-src 'self';
        form-action 'none'; base-uri 'none'; frame-ancestors 'none'`.
      security:
        - {}
      responses:
        '200':
          description: The file, with `Content-Security-Policy`, `X-Content-Type-Options` and `Cache-Control` headers.
          content:
            text/css:
              schema:
                type: string
        '400':
          $ref: '#/components/responses/BadRequest'
        default:
          $ref: '#/components/responses/Unexpected'
  /favicon.svg:
    get:
      operationId: getDashboardIcon
      tags: [dashboard]
      summary: The dashboard's icon
      description: |
        The page's icon.
        Needs no token (it carries no data); sent with `Content-Security-Policy: default-src 'none';
        script-src 'self'; style-src 'self'; img-src 'self' blob:; connect-src 'self';
        form-action 'none'; base-uri 'none'; frame-ancestors 'none'`.
      security:
        - {}
      responses:
        '200':
          description: The file, with `Content-Security-Policy`, `X-Content-Type-Options` and `Cache-Control` headers.
          content:
            image/svg+xml:
              schema:
                type: string
        '400':
          $ref: '#/components/responses/BadRequest'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/jobs:
    post:
      operationId: submitJob
      tags: [jobs]
      summary: Submit a scene
      description: |
        The body is a scene. Missing fields take their documented defaults (an empty object is
        the paper's Fig. 1 scene); unknown keys, wrong types, non-finite numbers and values out
        of range are `400` naming the field. If the cache holds an `ok` result for the scene's
        key the answer is `200` with state COMPLETE and no job; if a job with that key is
        already QUEUED or RUNNING the answer is `202` with that job (`deduplicated: true`);
        otherwise a new QUEUED job (`202`). A full queue is `503` with `Retry-After`.

        A scene whose cost exceeds the daemon's limits is `400` too, whatever its fields: its
        samples to `run.t_end` (t_end / output_dt + 1 samples of 5 Q + 4 values, 25 bytes each
        at most as JSON) above `--result-max` (128 MiB) names `run.output_dt`; its work estimate
        (Q + 6 head_nf²)² t_end above `--work-max` (3.1e8, 16 times the accurate preset over
        t_end 300) names `run.t_end`. Every job runs under a wall budget: the scene's
        `run.wall_budget` capped by `--job-wall-max` (3600 s), shown in `progress.wall_budget`.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/Scene'
            example:
              params:
                S: 15.5
              numerics:
                Q: 20
                head_nf: 2
                head_nq: 4
              run:
                t_end: 0.5
      responses:
        '200':
          description: Cache hit; the result is ready.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SubmitReply'
        '202':
          description: Accepted; a new job, or the active job with the same key.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SubmitReply'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '411':
          description: The body was sent with a `Transfer-Encoding` (chunked) instead of a `Content-Length`.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Error'
        '413':
          description: The body is larger than `--body-max` (default 1 MiB).
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Error'
        '415':
          description: The body is not sent as `application/json`.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Error'
        '503':
          description: The queue holds `--queue-max` jobs (code `queue_full`), or the daemon is stopping (code `unavailable`).
          headers:
            Retry-After:
              description: Seconds to wait before trying again.
              schema:
                type: integer
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Error'
        default:
          $ref: '#/components/responses/Unexpected'
    get:
      operationId: listJobs
      tags: [jobs]
      summary: List jobs
      parameters:
        - name: state
          in: query
          schema:
            $ref: '#/components/schemas/JobState'
        - $ref: '#/components/parameters/Limit'
        - name: cursor
          in: query
          description: The `next_cursor` of the previous page.
          schema:
            type: string
            pattern: '^[1-9][0-9]{0,17}$'
      responses:
        '200':
          description: Jobs in ascending id order.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/JobPage'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/jobs/{id}:
    get:
      operationId: getJob
      tags: [jobs]
      summary: One job
      parameters:
        - $ref: '#/components/parameters/JobId'
      responses:
        '200':
          description: The job.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Job'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/jobs/{id}:cancel:
    post:
      operationId: cancelJob
      tags: [jobs]
      summary: Cancel a job
      description: |
        A QUEUED job is CANCELED at once (`200`). A RUNNING job is asked to stop (`202`,
        `cancel_requested: true`) and becomes CANCELED within about a second. A job already
        in a terminal state is `409`.
      parameters:
        - $ref: '#/components/parameters/JobId'
      responses:
        '200':
          description: Canceled.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Job'
        '202':
          description: The running job will stop shortly.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Job'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          description: The job has already finished.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Error'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/results:
    get:
      operationId: listResults
      tags: [results]
      summary: Query the shared cache
      description: Each parameter given selects an exact match on that scene parameter.
      parameters:
        - name: S
          in: query
          schema:
            type: number
        - name: rho
          in: query
          schema:
            type: number
        - name: M
          in: query
          schema:
            type: number
        - name: kappa_c
          in: query
          schema:
            type: number
        - $ref: '#/components/parameters/Limit'
        - name: cursor
          in: query
          description: The `next_cursor` of the previous page.
          schema:
            $ref: '#/components/schemas/Key'
      responses:
        '200':
          description: Results in ascending key order.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ResultPage'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/results/{key}:
    get:
      operationId: getResult
      tags: [results]
      summary: One result (scene, metrics, cost)
      parameters:
        - $ref: '#/components/parameters/IfNoneMatch'
        - $ref: '#/components/parameters/ResultKey'
      responses:
        '200':
          description: The result, without its samples.
          headers:
            ETag:
              $ref: '#/components/headers/ETag'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Result'
        '304':
          description: Not modified; the client's copy (its ETag) is current.
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '500':
          description: >-
            The stored result does not decode (code `internal`, field naming the stored member,
            e.g. `extra.status`, `samples.Q`, `t_final` or `created`, as the merge checks it);
            nothing stored is sent undecoded.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Error'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/results/{key}/waveform:
    get:
      operationId: getWaveform
      tags: [results]
      summary: The sampled waveform
      description: |
        JSON by default (the samples object of the result); `Accept: text/csv` gives the
        waveform table of `archsim export` (waveform.csv): one row per sample and joint
        `j = 0..Q`, header `t_tau_d,s_L,x_L,y_L,theta_rad,kappa_per_L,m_dimensionless`. The
        columns are defined once, in docs/metrics.md ("Pictures and tables").
      parameters:
        - $ref: '#/components/parameters/IfNoneMatch'
        - $ref: '#/components/parameters/ResultKey'
      responses:
        '200':
          description: The samples.
          headers:
            ETag:
              $ref: '#/components/headers/ETag'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Samples'
            text/csv:
              schema:
                type: string
        '304':
          description: Not modified; the client's copy (its ETag) is current.
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '406':
          description: The Accept header allows neither JSON nor CSV.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Error'
        '500':
          description: >-
            The stored result does not decode (code `internal`, field naming the stored member,
            e.g. `extra.status`, `samples.Q`, `t_final` or `created`, as the merge checks it);
            nothing stored is sent undecoded.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Error'
        '503':
          description: >-
            Busy: as many replies from large stored waveforms (1 MiB or more) as half the HTTP
            threads are already in progress (code `unavailable`); try again after Retry-After.
          headers:
            Retry-After:
              description: Seconds to wait before trying again.
              schema:
                type: integer
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Error'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/results/{key}/plots/{name}.svg:
    get:
      operationId: getPlot
      tags: [results]
      summary: A plot of the result as SVG
      description: |
        Drawn on request from the stored samples by the engine's analysis: `waveform`
        (body-frame shapes over the final beat, paper Fig. 1b), `track` (path of the joint with
        the final flagellum, Fig. 1d), `limit_cycle` (m against kappa over the final beat,
        Fig. 1c) and `kymograph` (kappa over s and t). Any other name is `404` (field `name`).
      parameters:
        - $ref: '#/components/parameters/IfNoneMatch'
        - $ref: '#/components/parameters/ResultKey'
        - name: name
          in: path
          required: true
          schema:
            type: string
            pattern: '^[a-z0-9_-]{1,32}$'
      responses:
        '200':
          description: The picture.
          headers:
            ETag:
              $ref: '#/components/headers/ETag'
          content:
            image/svg+xml:
              schema:
                type: string
        '304':
          description: Not modified; the client's copy (its ETag) is current.
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '503':
          description: >-
            Busy: as many replies from large stored waveforms (1 MiB or more) as half the HTTP
            threads are already in progress (code `unavailable`); try again after Retry-After.
          headers:
            Retry-After:
              description: Seconds to wait before trying again.
              schema:
                type: integer
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Error'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/chains:
    post:
      operationId: submitChain
      tags: [chains]
      summary: Submit a continuation chain
      description: |
        The body is `{"scene": {...}, "steps": [{"path": value, ...}, ...], "from": KEY}`.
        Step i is the scene (every default filled) with step i's overrides (the field paths of
        `archsim run --set`), run from the final state of step i - 1 (model.md §0 D7: θ and m
        copied exactly, X0 and t reset); step 0 starts from the scene's own initial shape, or
        from the final state of the cached result `from`. Without `scene` (and with `from`)
        each step is its parent's scene with the step's overrides. Each step is an ordinary job
        keyed with its parent's key as lineage (docs/cache.md), exactly as `archsim chain` keys
        it: a step the cache holds needs no job, so a repeated chain — or the prefix it shares
        with a stored one — is answered from the cache. Steps are submitted one at a time, each
        once the step before it is COMPLETE; the first step that ends otherwise stops the chain
        (`failed_step`). Checked before anything is stored, `400` naming the field: the members,
        each step's scene (`steps[1].params.S`), a step or parent whose state has another size
        (`steps[1].numerics.Q`, `steps[0].effects.end_piece`, ...), a step's scene over the
        limits of `POST /v1/jobs` (`steps[0].run.output_dt` for `--result-max`,
        `steps[0].run.t_end` for `--work-max`), a `from` key that the cache
        does not hold or whose result did not end `ok` (`from`). The chain key (hash of the
        canonical chain text and the model version) names one chain: submitting it again returns
        it — `200` with `cached: true` when COMPLETE, `202` while it runs; a chain that ended
        CANCELED or SYSTEM_ERROR, or on a wall budget, is reopened from its failed step (`202`).
        When the queue is full a step waits in the chain and is submitted when a job ends.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/ChainSpec'
            example:
              scene:
                params:
                  S: 18
                  rho: 36.4
                  M: 900
                run:
                  output_dt: 0.1
                  stop_when_periodic: true
              steps:
                - params.kappa_c: 2.5
                - params.kappa_c: 3
                - params.kappa_c: 3.5
                - params.kappa_c: 3
                - params.kappa_c: 2.5
      responses:
        '200':
          description: The same chain exists and is COMPLETE, or every step was in the cache.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ChainSubmitReply'
        '202':
          description: Accepted; a new chain, the same chain still running, or a reopened one.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ChainSubmitReply'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '415':
          description: The body is not sent as `application/json`.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Error'
        default:
          $ref: '#/components/responses/Unexpected'
    get:
      operationId: listChains
      tags: [chains]
      summary: List chains
      parameters:
        - $ref: '#/components/parameters/Limit'
        - name: cursor
          in: query
          description: The `next_cursor` of the previous page.
          schema:
            type: string
            pattern: '^[1-9][0-9]{0,17}$'
      responses:
        '200':
          description: Chains in ascending id order (summaries, without steps).
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ChainPage'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/chains/{id}:
    get:
      operationId: getChain
      tags: [chains]
      summary: One chain
      description: |
        State, progress in steps, the step it stopped at, the spec as resolved, and each step
        submitted so far: its overrides (`label`), cache key, parent key, job, state and, once
        it has a result, the result's link and metrics. A GET also submits the next step when
        the last one has completed (a step finished by another process).
      parameters:
        - $ref: '#/components/parameters/ChainId'
      responses:
        '200':
          description: The chain.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Chain'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/chains/{id}:cancel:
    post:
      operationId: cancelChain
      tags: [chains]
      summary: Cancel a chain
      description: |
        No further step is submitted, and the step that is QUEUED or RUNNING is canceled (as
        `POST /v1/jobs/{id}:cancel` does) unless another open chain, study or sweep shares its
        job.
        `200` when no step was running (the chain is CANCELED), `202` when the running step was
        asked to stop (CANCELED within about a second), `409` when the chain has already ended.
      parameters:
        - $ref: '#/components/parameters/ChainId'
      responses:
        '200':
          description: Canceled.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Chain'
        '202':
          description: Its running step will stop shortly.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Chain'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          description: The chain has already ended.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Error'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/fits:
    post:
      operationId: submitFit
      tags: [fits]
      summary: Fit a tracked cell
      description: |
        The body holds the tracked cell as CSV text — `profile_csv` (header
        `s_um,mean_abs_kappa_per_um`: arclength in µm, mean |κ| in 1/µm) or `shapes_csv`
        (header `frame,point,x_um,y_um`: tracked points per frame, curvature computed by a
        tangent-angle line over `window_um`) — and the options of `archsim fit` (docs/fit.md).
        Every stored result of this model version with status `ok` and a sustained beat is
        ranked at once by the sum of squared differences of the two profiles over the tracked
        arclength only (or by R̄ with `rank: rbar`), with the flagellum length l in
        [`l_min_um`, `l_max_um`] minimised per result; then up to `refine` refinement runs
        around the best match in (M, κ_c) are queued as ordinary jobs, a round at a time (at
        most 8 runs, and at most `--queue-max`). The fit is a campaign stored in the database
        with its table, its options, its ranking and its runs: the daemon collects a round and
        queues the next when the round's jobs have ended (nobody needs to read the fit), and a
        restart — also after a kill — resumes it where it was. Each POST is a new fit (its runs
        are deduplicated jobs: a repeated fit runs nothing twice). `200` when it completed at
        once (nothing to refine), `202` otherwise. `400` names the member, or for a table the
        member with the line and column in the message (`profile_csv`: "line 4: s_um must
        increase ..."). `409` when 64 fits are open (QUEUED or RUNNING), the limit: cancel one
        or wait.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/FitSpec'
            example:
              profile_csv: "s_um,mean_abs_kappa_per_um\n0,0.033\n1,0.034\n2,0.033\n3,0.035\n"
              refine: 8
              rounds: 2
      responses:
        '200':
          description: The fit completed at once (no refinement run was needed or possible).
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Fit'
        '202':
          description: Accepted; the search is done, the first refinement round is queued.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Fit'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '409':
          description: 64 fits are open, the limit.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Error'
        '415':
          description: The body is not sent as `application/json`.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Error'
        default:
          $ref: '#/components/responses/Unexpected'
    get:
      operationId: listFits
      tags: [fits]
      summary: Page of fits
      description: Summaries with state and progress in runs (the ranking is in `GET /v1/fits/{id}`).
      parameters:
        - $ref: '#/components/parameters/Limit'
        - name: cursor
          in: query
          description: The `next_cursor` of the previous page.
          schema:
            type: string
            pattern: '^[1-9][0-9]{0,17}$'
      responses:
        '200':
          description: Fits in ascending id order.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/FitPage'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/fits/{id}:
    get:
      operationId: getFit
      tags: [fits]
      summary: One fit
      description: |
        State (QUEUED while its first round waits in the queue, RUNNING while a round's jobs
        run or the next round is being queued, COMPLETE once the budget, the rounds or the
        neighbours ran out, CANCELED), progress in rounds and runs, the ranking so far, the
        refinement (each round's steps and runs, every refinement run with its job). A read
        changes nothing.
      parameters:
        - $ref: '#/components/parameters/FitId'
      responses:
        '200':
          description: The fit.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Fit'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/fits/{id}:cancel:
    post:
      operationId: cancelFit
      tags: [fits]
      summary: Cancel a fit
      description: |
        No further round is planned, and every QUEUED or RUNNING job of its refinement runs that
        no other open fit, sweep, study or chain shares is canceled (as `POST
        /v1/jobs/{id}:cancel` does). `200` when none was running, `202` when running jobs were
        asked to stop (the fit is CANCELED once they have), `409` when the fit has already
        ended. The ranking so far stays readable.
      parameters:
        - $ref: '#/components/parameters/FitId'
      responses:
        '200':
          description: Canceled.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/FitSummary'
        '202':
          description: Its running jobs will stop shortly.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/FitSummary'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          description: The fit has already ended.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Error'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/fits/{id}/ranking.csv:
    get:
      operationId: getFitRankingCsv
      tags: [fits]
      summary: The ranking as CSV
      description: '`rank,S,rho,M,kappa_c,l_um,ssd,rbar,n_used,refined,key`, the first `top` candidates (as `archsim fit` writes ranking.csv).'
      parameters:
        - $ref: '#/components/parameters/FitId'
      responses:
        '200':
          description: The CSV.
          content:
            text/csv:
              schema:
                type: string
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/fits/{id}/profile.svg:
    get:
      operationId: getFitProfileSvg
      tags: [fits]
      summary: The tracked and the best simulated profile
      description: Mean |κ| against arclength in µm, tracked (red) and the best match's scaled by its l (blue).
      parameters:
        - $ref: '#/components/parameters/FitId'
      responses:
        '200':
          description: The SVG.
          content:
            image/svg+xml:
              schema:
                type: string
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/fits/{id}/waveforms.svg:
    get:
      operationId: getFitWaveformsSvg
      tags: [fits]
      summary: The best match's waveform and the tracked frames
      description: Body-frame shapes in µm, the simulation's final beat (blue) and, for a fit of shapes, up to 12 tracked frames (red).
      parameters:
        - $ref: '#/components/parameters/FitId'
      responses:
        '200':
          description: The SVG.
          content:
            image/svg+xml:
              schema:
                type: string
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/studies:
    post:
      operationId: submitStudy
      tags: [studies]
      summary: Submit an accuracy study
      description: |
        The body is a study spec: a scene, ladders of Q, head_nf:head_nq, eps and rtol, a
        reference, `t_end`, a wall budget and `quick`, every member optional with the defaults
        of `archsim study accuracy` (docs/accuracy.md). The study is planned as the CLI plans
        it; each run is an ordinary job keyed by the cache key of its scene with
        `run.wall_budget` taken out, so a run whose result is cached needs no job and a run
        that is QUEUED or RUNNING for anyone is shared. Bad input is `400` naming the JSON path
        (`ladders.Q[1]`, `scene.params.S`, `reference.head_nq`), also for a rung whose scene is
        invalid. The study key (the hash of the canonical study text and the model version)
        names one study: submitting it again returns it, `200` when it is COMPLETE
        (`cached: true`), `202` while it runs (`deduplicated: true`); a study that ended
        otherwise is reopened (its runs without a result submitted again, `202`). A new study is
        `202`. When the queue has no room for all of the study's new jobs the answer is `503`
        and nothing is submitted.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/StudySpec'
            example:
              scene:
                numerics:
                  Q: 20
                  head_nf: 2
                  head_nq: 4
              t_end: 0.2
              ladders:
                Q: [20, 40]
                head:
                  - head_nf: 2
                    head_nq: 4
                eps: []
                rtol: []
              reference:
                Q: 40
                head_nf: 2
                head_nq: 4
                rtol: 0.0001
      responses:
        '200':
          description: The same study exists and is COMPLETE.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/StudySubmitReply'
        '202':
          description: Accepted; a new study, the same study still running, or a reopened one.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/StudySubmitReply'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '415':
          description: The body is not sent as `application/json`.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Error'
        '503':
          description: The queue has no room for the study's new jobs (code `queue_full`), or the daemon is stopping (code `unavailable`).
          headers:
            Retry-After:
              description: Seconds to wait before trying again.
              schema:
                type: integer
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Error'
        default:
          $ref: '#/components/responses/Unexpected'
    get:
      operationId: listStudies
      tags: [studies]
      summary: List studies
      parameters:
        - $ref: '#/components/parameters/Limit'
        - name: cursor
          in: query
          description: The `next_cursor` of the previous page.
          schema:
            type: string
            pattern: '^[1-9][0-9]{0,17}$'
      responses:
        '200':
          description: Studies in ascending id order (summaries, without runs and table).
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/StudyPage'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/studies/{id}:
    get:
      operationId: getStudy
      tags: [studies]
      summary: One study
      description: |
        State, progress (runs done of total, each run's job and state), the spec as resolved,
        and once every run has ended the table: the reference, one row per rung (its errors,
        null where undefined — no result, no beat — its status and costs) and the observed
        orders. The table is made by the first request that finds every run ended and stored
        with the study.
      parameters:
        - $ref: '#/components/parameters/StudyId'
      responses:
        '200':
          description: The study.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Study'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/studies/{id}:cancel:
    post:
      operationId: cancelStudy
      tags: [studies]
      summary: Cancel a study
      description: |
        Cancels every QUEUED or RUNNING job of the study's runs that no other open study, chain
        or sweep shares (as `POST /v1/jobs/{id}:cancel` does). `200` when none was running (the study is
        CANCELED), `202` when running jobs were asked to stop (CANCELED within about a second),
        `409` when the study has already ended.
      parameters:
        - $ref: '#/components/parameters/StudyId'
      responses:
        '200':
          description: Canceled.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Study'
        '202':
          description: Its running jobs will stop shortly.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Study'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          description: The study has already ended.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Error'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/studies/{id}/accuracy.csv:
    get:
      operationId: getStudyAccuracyCsv
      tags: [studies]
      summary: The study's accuracy.csv
      description: One row per rung and metric, as `archsim study accuracy` writes it (docs/accuracy.md).
      parameters:
        - $ref: '#/components/parameters/StudyId'
      responses:
        '200':
          description: The CSV.
          content:
            text/csv:
              schema:
                type: string
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          $ref: '#/components/responses/StudyNotDone'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/studies/{id}/orders.csv:
    get:
      operationId: getStudyOrdersCsv
      tags: [studies]
      summary: The study's orders.csv
      description: One row per knob and metric, the observed order of convergence.
      parameters:
        - $ref: '#/components/parameters/StudyId'
      responses:
        '200':
          description: The CSV.
          content:
            text/csv:
              schema:
                type: string
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          $ref: '#/components/responses/StudyNotDone'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/studies/{id}/work_precision.svg:
    get:
      operationId: getStudyWorkPrecision
      tags: [studies]
      summary: The study's work-precision diagram
      description: Error against wall seconds per beat, one log-log panel per metric, a line per knob.
      parameters:
        - $ref: '#/components/parameters/StudyId'
      responses:
        '200':
          description: The picture.
          content:
            image/svg+xml:
              schema:
                type: string
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          $ref: '#/components/responses/StudyNotDone'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/sweeps:
    post:
      operationId: submitSweep
      tags: [sweeps]
      summary: Submit a parameter sweep
      description: |
        The body is `{"scene": {...}, "grid": ["path=SPEC", ...]}` or `{"scene": {...},
        "points": [{"path": value, ...}, ...]}`. A grid axis is `archsim sweep --grid`'s
        argument, parsed by the same code: SPEC is a comma list of single values (`900`, an
        enum name `none`) and ranges `a:step:b` (b included when a whole number of steps
        reaches it; values rounded to 12 significant digits); the tuples are the cartesian
        product, the last axis varying fastest (at most 8 axes and 100000 tuples). A point is
        a set of field paths and JSON values (as `archsim run --set`). Each tuple's scene is the
        scene with its values applied, exactly as `archsim sweep` builds it, and each tuple is
        an ordinary job keyed by the cache key of that scene: a tuple whose result is cached
        needs no job, a tuple that is QUEUED or RUNNING for anyone shares that job, so a sweep
        overlapping an earlier one runs only its new tuples (`new_jobs`). The sweep and all of
        its jobs are stored in one transaction, or nothing is. Checked first, `400` naming the
        field: the members, the grid (`grid[1]`: no `=`, an empty value, a trailing comma, a
        range that does not reach its end, a path swept twice), each tuple's scene (`grid[0]`
        for the axis whose value is refused, `points[3].params.S`, `scene.params.S` for the base
        scene), each tuple against the daemon's per-run limits (`points[5].run.t_end` for
        `--work-max`, `points[5].run.output_dt` for `--result-max`; a grid's tuples are numbered
        in grid order), more than 100000 tuples (`grid`), and more new jobs than the queue
        admits at all (`grid` or `points`, naming `--queue-max` and the number needed). When the
        new jobs fit `--queue-max` but not the queue's room now, `503` (nothing submitted). The
        sweep key (the hash of the columns, each tuple's values and cache key, and the model
        version) names one sweep: submitting it again returns it, `200` with `cached: true` when
        COMPLETE, `202` while it runs; one that ended otherwise is reopened under its id (its
        tuples without an `ok` result submitted again, `202`). A new sweep is `202`, or `200`
        when every tuple was in the cache.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/SweepSpec'
            example:
              scene:
                run:
                  t_end: 250
              grid:
                - params.M=100,500,900,1300,1700
                - params.kappa_c=1:0.5:3,4,5
      responses:
        '200':
          description: The same sweep exists and is COMPLETE, or every tuple was in the cache.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SweepSubmitReply'
        '202':
          description: Accepted; a new sweep, the same sweep still running, or a reopened one.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SweepSubmitReply'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '415':
          description: The body is not sent as `application/json`.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Error'
        '503':
          description: The queue has no room for the sweep's new jobs now (code `queue_full`), or the daemon is stopping (code `unavailable`).
          headers:
            Retry-After:
              description: Seconds to wait before trying again.
              schema:
                type: integer
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Error'
        default:
          $ref: '#/components/responses/Unexpected'
    get:
      operationId: listSweeps
      tags: [sweeps]
      summary: List sweeps
      description: Summaries with state and progress in tuples, for a dashboard to poll.
      parameters:
        - $ref: '#/components/parameters/Limit'
        - name: cursor
          in: query
          description: The `next_cursor` of the previous page.
          schema:
            type: string
            pattern: '^[1-9][0-9]{0,17}$'
      responses:
        '200':
          description: Sweeps in ascending id order (summaries, without their tuples).
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SweepPage'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/sweeps/{id}:
    get:
      operationId: getSweep
      tags: [sweeps]
      summary: One sweep
      description: |
        State (the job vocabulary, derived from its tuples as a study's state is), progress in
        tuples (`done` COMPLETE — `cached` of them answered from the cache —, `failed` ended
        otherwise, `running`, `queued`), the swept columns, and every tuple: its index, values,
        label, cache key, job (null when cached), state and result link.
      parameters:
        - $ref: '#/components/parameters/SweepId'
      responses:
        '200':
          description: The sweep.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Sweep'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/sweeps/{id}:cancel:
    post:
      operationId: cancelSweep
      tags: [sweeps]
      summary: Cancel a sweep
      description: |
        Cancels every QUEUED or RUNNING job of the sweep's tuples that no other open sweep,
        study or chain shares (as `POST /v1/jobs/{id}:cancel` does). `200` when none was
        running, `202` when running jobs were asked to stop (CANCELED within about a second),
        `409` when the sweep has already ended.
      parameters:
        - $ref: '#/components/parameters/SweepId'
      responses:
        '200':
          description: Canceled.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SweepSummary'
        '202':
          description: Its running jobs will stop shortly.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SweepSummary'
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          description: The sweep has already ended.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Error'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/sweeps/{id}/table:
    get:
      operationId: getSweepTable
      tags: [sweeps]
      summary: The sweep's table as JSON
      description: |
        The cells of `table.csv`: `columns` is its header, each row an object keyed by column
        (numbers as numbers, empty cells null). Available at any time; a tuple still pending has
        a null status.
      parameters:
        - $ref: '#/components/parameters/SweepId'
      responses:
        '200':
          description: The table.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SweepTable'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/sweeps/{id}/table.csv:
    get:
      operationId: getSweepTableCsv
      tags: [sweeps]
      summary: The sweep's table.csv
      description: |
        One row per tuple in sweep order, the columns of `archsim sweep`'s `DIR/table.csv`
        (docs/cli.md "sweep"): the swept paths, `stop_reason`, `beat_class`, `period_tau_d`,
        `frequency_per_tau_d`, `vsl_per_beat_L`, `vap_per_beat_L`, `yaw_rad`, `amplitude_L`,
        `wavenumber_per_L`, `beats_simulated`, `wall_s`, `status` (empty while the tuple is
        pending; the result's status, or its job's error code when it has no result), `key`,
        `error`; written by the CLI's row producer from the stored results.
      parameters:
        - $ref: '#/components/parameters/SweepId'
      responses:
        '200':
          description: The CSV.
          content:
            text/csv:
              schema:
                type: string
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/sweeps/{id}/phase.svg:
    get:
      operationId: getSweepPhase
      tags: [sweeps]
      summary: The sweep's phase map
      description: |
        The picture `archsim phase` draws from the table (docs/cli.md "phase"): a cell per (x, y)
        tuple coloured by beat class with vsl per beat printed, pending tuples as empty
        outlines. x and y are two swept columns (default `params.kappa_c` and `params.M` when
        swept, else the last and the first column); `400` naming `x` or `y` for a column that is
        not swept, a sweep of one column, or two tuples in one cell (a third axis).
      parameters:
        - $ref: '#/components/parameters/SweepId'
        - name: x
          in: query
          description: The column across.
          schema:
            type: string
        - name: y
          in: query
          description: The column up.
          schema:
            type: string
      responses:
        '200':
          description: The picture.
          content:
            image/svg+xml:
              schema:
                type: string
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        default:
          $ref: '#/components/responses/Unexpected'
components:
  securitySchemes:
    bearer:
      type: http
      scheme: bearer
      description: The first line of the daemon's `--token-file`, without surrounding blanks (16..1024 characters; the scheme name is case-insensitive).
  headers:
    ETag:
      description: For a result with status ok (which never changes), the quoted cache key with a suffix naming the representation; absent otherwise.
      schema:
        type: string
  parameters:
    JobId:
      name: id
      in: path
      required: true
      description: A positive integer job id.
      schema:
        type: integer
        minimum: 1
    StudyId:
      name: id
      in: path
      required: true
      description: A positive integer study id.
      schema:
        type: integer
        minimum: 1
    SweepId:
      name: id
      in: path
      required: true
      description: A positive integer sweep id.
      schema:
        type: integer
        minimum: 1
    FitId:
      name: id
      in: path
      required: true
      description: A positive integer fit id.
      schema:
        type: integer
        minimum: 1
    ChainId:
      name: id
      in: path
      required: true
      description: A positive integer chain id.
      schema:
        type: integer
        minimum: 1
    ResultKey:
      name: key
      in: path
      required: true
      schema:
        $ref: '#/components/schemas/Key'
    IfNoneMatch:
      name: If-None-Match
      in: header
      description: An ETag from an earlier answer; a result with status ok never changes.
      schema:
        type: string
    Limit:
      name: limit
      in: query
      description: Page size.
      schema:
        type: integer
        minimum: 1
        maximum: 1000
        default: 100
  responses:
    BadRequest:
      description: Malformed input; `field` names the offending part.
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
    Unauthorized:
      description: A bearer token is required (daemon started with `--token-file`).
      headers:
        WWW-Authenticate:
          description: Always `Bearer`.
          schema:
            type: string
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
    StudyNotDone:
      description: The study is QUEUED or RUNNING; its files are made when every run has ended.
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
    NotFound:
      description: No such job, result, plot, study, chain or sweep.
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
    Unexpected:
      description: The database failed (`500`, code `internal`) or was busy (`503`, code `unavailable`, with `Retry-After`).
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
  schemas:
    Error:
      type: object
      required: [error]
      properties:
        error:
          type: object
          required: [code, message, field]
          properties:
            code:
              type: string
              enum: [bad_request, unauthorized, not_found, method_not_allowed, not_acceptable,
                     conflict, payload_too_large, unsupported_media_type, internal, queue_full,
                     unavailable]
            message:
              type: string
            field:
              type: [string, 'null']
              description: JSON path of the scene field, or the parameter or header name.
      example:
        error:
          code: bad_request
          message: params.S must be a number (got string)
          field: params.S
    Key:
      type: string
      description: Cache key, the lower-case hex SHA-256 of the canonical scene text, model version and lineage.
      pattern: '^[0-9a-f]{64}$'
    JobState:
      type: string
      enum: [QUEUED, RUNNING, COMPLETE, NUMERICAL_ERROR, SYSTEM_ERROR, CANCELED]
    Timestamp:
      type: [string, 'null']
      format: date-time
      description: RFC 3339 UTC with milliseconds; null until it happens.
    Scene:
      type: object
      description: |
        What to simulate. Every field has a default, a unit and a valid range (docs/scene.md,
        generated from the engine's field table); unknown keys are rejected.
      additionalProperties: false
      properties:
        params:
          type: object
          description: Dimensionless groups S, rho, M, kappa_c and the derived constants.
        effects:
          type: object
          description: Which physics to include (hydrodynamics, head, anchor, repulsion, active law, stiffness, end piece).
        numerics:
          type: object
          description: Discretisation sizes, regularisation lengths and CVODE tolerances.
        run:
          type: object
          description: Stop rules, output sampling and initial condition.
        units:
          type: object
          description: Dimensional scales of the CASA kinematics (flagellum length in um, tau_d in s, frame rate in Hz); the dynamics do not read them.
        initial:
          type: object
          description: A user initial shape (run.initial = user) with theta, m and x0 arrays.
    SubmitReply:
      type: object
      required: [id, key, state, cached, deduplicated, links]
      properties:
        id:
          type: [integer, 'null']
          description: The job id; null for a cache hit.
        key:
          $ref: '#/components/schemas/Key'
        state:
          $ref: '#/components/schemas/JobState'
        cached:
          type: boolean
        deduplicated:
          type: boolean
          description: True when an identical job was already QUEUED or RUNNING.
        links:
          type: object
          properties:
            self:
              type: string
            result:
              type: string
    Progress:
      type: [object, 'null']
      properties:
        t:
          type: number
          description: Simulated time reached (tau_d).
        t_end:
          type: number
        fraction:
          type: number
        steps:
          type: integer
        wall:
          type: number
          description: Wall seconds so far.
        beats:
          type: integer
          description: Complete beats so far.
        max_beats:
          type: [integer, 'null']
          description: The run's beat cap (run.max_beats), null when there is none.
        residual:
          type: [number, 'null']
          description: Current periodicity residual (rad); null before two beats.
        wall_budget:
          type: [number, 'null']
          description: Wall seconds the run may take — the scene's run.wall_budget capped by the daemon's `--job-wall-max` (default 3600); null when neither sets one. A run that reaches it ends NUMERICAL_ERROR with code `wall_budget`.
    Job:
      type: object
      required: [id, key, state, progress, cancel_requested, attempts, created, started, finished, error, links]
      properties:
        id:
          type: integer
        key:
          $ref: '#/components/schemas/Key'
        state:
          $ref: '#/components/schemas/JobState'
        progress:
          $ref: '#/components/schemas/Progress'
        cancel_requested:
          type: boolean
        attempts:
          type: integer
          description: Times a worker claimed the job (a restart counts). A job found RUNNING at start-up after the daemon's `--max-attempts` claims (default 3) ends SYSTEM_ERROR with error code `attempts`.
        created:
          $ref: '#/components/schemas/Timestamp'
        started:
          $ref: '#/components/schemas/Timestamp'
        finished:
          $ref: '#/components/schemas/Timestamp'
        error:
          type: [object, 'null']
          properties:
            code:
              type: string
              description: Stable slug of the engine status (cvode, canceled, internal, ...); with `--executor slurm` also how the Slurm task ended without a usable result, `slurm_timeout` (Slurm's time limit; the partial result is stored under the key), `slurm_node_fail`, `slurm_failed`, `slurm_out_of_memory`, `slurm_lost`, ... (docs/slurm.md).
            message:
              type: [string, 'null']
            field:
              type: [string, 'null']
        links:
          type: object
          properties:
            self:
              type: string
            result:
              type: string
    JobPage:
      type: object
      required: [jobs, next_cursor]
      properties:
        jobs:
          type: array
          items:
            $ref: '#/components/schemas/Job'
        next_cursor:
          type: [string, 'null']
    ResultSummary:
      type: object
      required: [key, status, model_version, lineage, params, created, links]
      properties:
        key:
          $ref: '#/components/schemas/Key'
        status:
          type: string
          description: How the run ended, "ok" or an engine status slug.
        model_version:
          type: integer
        lineage:
          type: string
          description: What the key was made from (docs/cache.md), "parabola", "user:<sha256 of the initial arrays>" or "result:<parent key>".
        params:
          type: object
          properties:
            S:
              type: number
            rho:
              type: number
            M:
              type: number
            kappa_c:
              type: number
        created:
          $ref: '#/components/schemas/Timestamp'
        links:
          type: object
          properties:
            self:
              type: string
            waveform:
              type: string
    Result:
      allOf:
        - $ref: '#/components/schemas/ResultSummary'
        - type: object
          properties:
            scene:
              type: object
              description: The full scene as used, every default filled.
            error:
              type: [object, 'null']
            metrics:
              oneOf:
                - $ref: '#/components/schemas/Metrics'
                - type: 'null'
            diagnostics:
              type: object
              description: Run diagnostics written by the engine (force and moment balance, distances, conditioning).
            cost:
              type: [object, 'null']
              description: Wall times and counters of the run.
            t_final:
              type: [number, 'null']
            waveform_format:
              type: [string, 'null']
    Metrics:
      type: object
      description: Metrics of the final stable beats (docs/metrics.md); null where the run has no such quantity.
      properties:
        beating:
          type: boolean
        period:
          type: [number, 'null']
        frequency:
          type: [number, 'null']
        vsl_per_beat:
          type: [number, 'null']
        vap_per_beat:
          type: [number, 'null']
        yaw:
          type: [number, 'null']
        lateral_amplitude:
          type: [number, 'null']
        amplitude:
          type: [number, 'null']
        wavenumber:
          type: [number, 'null']
        mean_abs_curvature:
          type: array
          items:
            type: [number, 'null']
        beat_class:
          type: string
          enum: [none, penetrative, activated, hyperactivated]
        periodicity_residual:
          type: [number, 'null']
        period_change:
          type: [number, 'null']
        beats_simulated:
          type: integer
        beats_averaged:
          type: integer
        stop_reason:
          type: string
          enum: [periodic, no_beat, max_beats, t_end, self_contact, wall_budget, numerical_failure, canceled]
        t_begin:
          type: [number, 'null']
        t_end:
          type: [number, 'null']
        per_beat:
          type: object
          description: |
            Every complete beat of the record (docs/metrics.md section 3.3), each array of
            beats_simulated entries: beat b from crossing t[b] for period[b] (tau_d); residual
            (rad), period_change and amplitude_change against beat b - 1 by the stop test's
            comparisons (null for the first beat); rotation (rad) of the swimming direction and
            displacement dx, dy (L, lab frame) of the joint over the beat. Absent when there is no
            complete beat.
          required: [t, period, residual, period_change, amplitude_change, rotation, dx, dy]
          additionalProperties: false
          properties:
            t: {type: array, items: {type: number}}
            period: {type: array, items: {type: number}}
            residual: {type: array, items: {type: [number, 'null']}}
            period_change: {type: array, items: {type: [number, 'null']}}
            amplitude_change: {type: array, items: {type: [number, 'null']}}
            rotation: {type: array, items: {type: number}}
            dx: {type: array, items: {type: number}}
            dy: {type: array, items: {type: number}}
        casa:
          type: object
          description: |
            CASA kinematics of the head-centroid track over the averaged beats moved back by half a
            period (docs/metrics.md section 3.1): per beat and per flagellum length L, and in um and
            seconds with the scene's units (units.length_um, units.tau_d, units.frame_rate).
          properties:
            t_begin:
              type: [number, 'null']
              description: Start of the track window (tau_d).
            t_end:
              type: [number, 'null']
              description: End of the track window (tau_d).
            points:
              type: integer
              description: Track points used (frames at units.frame_rate, or every stored sample).
            vcl:
              type: [number, 'null']
              description: Curvilinear path length per beat (L).
            vap:
              type: [number, 'null']
              description: Path length of the one-period running mean per beat (L).
            vsl:
              type: [number, 'null']
              description: First-to-last distance per beat (L).
            lin:
              type: [number, 'null']
              description: vsl / vcl.
            str:
              type: [number, 'null']
              description: vsl / vap.
            wob:
              type: [number, 'null']
              description: vap / vcl.
            alh:
              type: [number, 'null']
              description: Twice the largest riser (track to average path) of each beat, mean over beats (L).
            bcf:
              type: [number, 'null']
              description: Crossings of the average path per beat.
            beat_frequency_hz:
              type: [number, 'null']
              description: 1 / (period tau_d) (Hz).
            vcl_um_s:
              type: [number, 'null']
              description: VCL (um/s).
            vap_um_s:
              type: [number, 'null']
              description: VAP (um/s).
            vsl_um_s:
              type: [number, 'null']
              description: VSL (um/s).
            alh_um:
              type: [number, 'null']
              description: ALH (um).
            bcf_hz:
              type: [number, 'null']
              description: BCF (crossings per second).
            motility:
              type: string
              enum: [undetermined, immotile, non_progressive, slow_progressive, rapid_progressive]
              description: WHO laboratory manual (6th ed., 2021) category from vap_um_s (docs/metrics.md section 4).
    ResultPage:
      type: object
      required: [results, next_cursor]
      properties:
        results:
          type: array
          items:
            $ref: '#/components/schemas/ResultSummary'
        next_cursor:
          type: [string, 'null']
    Samples:
      type: object
      description: Row-major by sample; per-sample arrays of arrays.
      properties:
        Q:
          type: integer
        n_m:
          type: integer
        s_segments:
          type: array
          items:
            type: number
        s_joints:
          type: array
          items:
            type: number
        t:
          type: array
          items:
            type: number
        x0:
          type: array
          items:
            type: number
        y0:
          type: array
          items:
            type: number
        phi:
          type: array
          items:
            type: number
        theta:
          type: array
          items:
            type: array
            items:
              type: [number, 'null']
        m:
          type: array
          items:
            type: array
            items:
              type: [number, 'null']
        kappa:
          type: array
          items:
            type: array
            items:
              type: [number, 'null']
        x:
          type: array
          items:
            type: array
            items:
              type: [number, 'null']
        y:
          type: array
          items:
            type: array
            items:
              type: [number, 'null']
    StudySpec:
      type: object
      description: |
        Every member is optional; missing ones take the defaults of `archsim study accuracy`
        (the quick set's when `quick` is true). An empty ladder leaves that knob alone.
      additionalProperties: false
      properties:
        scene:
          $ref: '#/components/schemas/Scene'
        quick:
          type: boolean
          description: The quick set (ladders Q 20, 40; head 2:6; eps 0.02, 0.01; rtol 1e-3, 1e-4; reference Q 60, head 4:10, rtol 1e-5; t_end 40; the scene at Q 20, head 2:6).
          default: false
        t_end:
          type: number
          exclusiveMinimum: 0
          description: run.t_end of every run (tau_d); 300, or 40 with quick.
        wall_budget:
          type: number
          minimum: 0
          description: run.wall_budget of every run (s); 0 = none. Not in the runs' cache keys.
          default: 0
        ladders:
          type: object
          additionalProperties: false
          properties:
            Q:
              type: array
              maxItems: 16
              items:
                type: integer
                minimum: 1
              description: numerics.Q rungs (multiples of 20 with the end piece); default 20, 40, 60, 80, 120.
            head:
              type: array
              maxItems: 16
              items:
                $ref: '#/components/schemas/HeadResolution'
              description: head_nf:head_nq rungs; default 2:6, 4:10, 6:16.
            eps:
              type: array
              maxItems: 16
              items:
                type: number
                exclusiveMinimum: 0
              description: eps_flag = eps_head rungs, compared with the smallest; default 0.02, 0.01, 0.005.
            rtol:
              type: array
              maxItems: 16
              items:
                type: number
                exclusiveMinimum: 0
              description: CVODE rtol rungs (atol = rtol/100); default 1e-3, 1e-4, 1e-5, 1e-6.
        reference:
          type: object
          additionalProperties: false
          description: The reference run's Q, head and rtol (default 160, 8:24, 1e-8); its eps is the scene's.
          properties:
            Q:
              type: integer
              minimum: 1
            head_nf:
              type: integer
              minimum: 1
            head_nq:
              type: integer
              minimum: 1
            rtol:
              type: number
              exclusiveMinimum: 0
    HeadResolution:
      type: object
      required: [head_nf, head_nq]
      additionalProperties: false
      properties:
        head_nf:
          type: integer
          minimum: 1
        head_nq:
          type: integer
          minimum: 1
    StudyState:
      type: string
      description: QUEUED (no run started), RUNNING, then COMPLETE (every run ok), NUMERICAL_ERROR (some run failed numerically), SYSTEM_ERROR (some run has no result), CANCELED.
      enum: [QUEUED, RUNNING, COMPLETE, NUMERICAL_ERROR, SYSTEM_ERROR, CANCELED]
    StudySummary:
      type: object
      required: [id, key, state, cancel_requested, created, finished, progress, links]
      properties:
        id:
          type: integer
        key:
          $ref: '#/components/schemas/Key'
        state:
          $ref: '#/components/schemas/StudyState'
        cancel_requested:
          type: boolean
        created:
          $ref: '#/components/schemas/Timestamp'
        finished:
          $ref: '#/components/schemas/Timestamp'
        progress:
          type: object
          required: [runs_total, runs_done]
          properties:
            runs_total:
              type: integer
            runs_done:
              type: integer
              description: Runs in a terminal state.
            runs:
              type: array
              items:
                $ref: '#/components/schemas/StudyRun'
        links:
          type: object
          properties:
            self:
              type: string
            cancel:
              type: string
            accuracy_csv:
              type: string
            orders_csv:
              type: string
            work_precision_svg:
              type: string
    StudyRun:
      type: object
      required: [label, key, job_id, state, result_status, result]
      properties:
        label:
          type: string
          description: reference, eps=0.005, Q=60, ...
        key:
          $ref: '#/components/schemas/Key'
        job_id:
          type: [integer, 'null']
          description: The job computing it; null when the result was cached at submit.
        state:
          $ref: '#/components/schemas/JobState'
        error_code:
          type: [string, 'null']
          description: Its job's error code (canceled, attempts, ...), null if none.
        result_status:
          type: [string, 'null']
        result:
          type: [string, 'null']
    StudySubmitReply:
      allOf:
        - $ref: '#/components/schemas/StudySummary'
        - type: object
          required: [cached, deduplicated]
          properties:
            cached:
              type: boolean
              description: The study existed and is COMPLETE.
            deduplicated:
              type: boolean
              description: The study existed and is still running.
    Study:
      allOf:
        - $ref: '#/components/schemas/StudySummary'
        - type: object
          properties:
            spec:
              type: object
              description: The resolved spec (ladders, reference, the base scene with every default, t_end, wall_budget).
            table:
              oneOf:
                - $ref: '#/components/schemas/StudyTable'
                - type: 'null'
    StudyTable:
      type: object
      required: [reference, rows, orders]
      properties:
        reference:
          type: object
          description: run, key, status, stop_reason, Q, head_nf, head_nq, rtol, atol, eps, frequency, vsl_per_beat, wall_per_beat_s.
        rows:
          type: array
          items:
            type: object
            description: |
              One rung: knob, rung, h, run, key, reference (its reference run, "self" for the
              eps reference), eps_reference, status (the run's status, or why it has no result:
              canceled, ...), stop_reason, errors {frequency, vsl_per_beat, mean_abs_curvature,
              waveform, waveform_phase_0 ... 0.75: number or null}, fitted, value and
              reference_value ({frequency, vsl_per_beat} of the run and of its reference over
              the compared window), window_end_beat (both are compared over the beats ending
              with this one, the last both have; null without a complete beat), cost
              {wall_per_beat_s, wall_s, steps, rhs_evals, jac_evals, beats_simulated}.
        orders:
          type: array
          items:
            type: object
            description: knob, h, metric, order (null with fewer than 2 rungs), rungs_used, reference_limited, reference_error_estimate, compared_with (finest_rung — the ladder's own finest rung, for ladders of 3 rungs or more and for eps — or reference), rungs.
    SweepSpec:
      type: object
      additionalProperties: false
      description: Exactly one of `grid` and `points`.
      properties:
        scene:
          type: object
          description: The base scene (docs/scene.md); default the default scene.
        grid:
          type: array
          minItems: 1
          maxItems: 8
          items:
            type: string
            description: '`path=SPEC`, as `archsim sweep --grid`.'
        points:
          type: array
          minItems: 1
          maxItems: 100000
          items:
            type: object
            description: Field path to JSON value (as `archsim run --set`).
            additionalProperties: true
    SweepSummary:
      type: object
      required: [id, key, state, cancel_requested, created, finished, progress, links]
      properties:
        id:
          type: integer
        key:
          $ref: '#/components/schemas/Key'
        state:
          $ref: '#/components/schemas/JobState'
        cancel_requested:
          type: boolean
        created:
          $ref: '#/components/schemas/Timestamp'
        finished:
          $ref: '#/components/schemas/Timestamp'
        progress:
          type: object
          required: [tuples_total, done, cached, failed, running, queued]
          properties:
            tuples_total:
              type: integer
            done:
              type: integer
              description: Tuples COMPLETE (the cached ones included).
            cached:
              type: integer
              description: Tuples answered from the cache at submit, without a job.
            failed:
              type: integer
              description: Tuples ended NUMERICAL_ERROR, SYSTEM_ERROR or CANCELED.
            running:
              type: integer
            queued:
              type: integer
        links:
          type: object
          properties:
            self:
              type: string
            cancel:
              type: string
            table:
              type: string
            table_csv:
              type: string
            phase_svg:
              type: string
    SweepSubmitReply:
      allOf:
        - $ref: '#/components/schemas/SweepSummary'
        - type: object
          required: [cached, deduplicated, new_jobs]
          properties:
            cached:
              type: boolean
              description: COMPLETE without a new job.
            deduplicated:
              type: boolean
              description: The sweep existed and is still running.
            new_jobs:
              type: integer
              description: Jobs this submit created (the tuples neither cached nor already queued or running).
    SweepPoint:
      type: object
      required: [index, label, values, key, job_id, state, cached, error_code, result_status, result]
      properties:
        index:
          type: integer
        label:
          type: string
          description: '`M=900 kappa_c=2`: the last component of each swept path and the value.'
        values:
          type: object
          description: Swept path to the tuple's value as the table shows it.
          additionalProperties:
            type: string
        key:
          $ref: '#/components/schemas/Key'
        job_id:
          type: [integer, 'null']
          description: The job computing it; null when the result was cached at submit.
        state:
          $ref: '#/components/schemas/JobState'
        cached:
          type: boolean
        error_code:
          type: [string, 'null']
        result_status:
          type: [string, 'null']
        result:
          type: [string, 'null']
    Sweep:
      allOf:
        - $ref: '#/components/schemas/SweepSummary'
        - type: object
          required: [columns, points]
          properties:
            columns:
              type: array
              items:
                type: string
              description: The swept paths, the table's first columns.
            points:
              type: array
              items:
                $ref: '#/components/schemas/SweepPoint'
    SweepTable:
      type: object
      required: [columns, rows]
      properties:
        columns:
          type: array
          items:
            type: string
        rows:
          type: array
          items:
            type: object
            additionalProperties:
              type: [string, number, 'null']
    SweepPage:
      type: object
      required: [sweeps, next_cursor]
      properties:
        sweeps:
          type: array
          items:
            $ref: '#/components/schemas/SweepSummary'
        next_cursor:
          type: [string, 'null']
    StudyPage:
      type: object
      required: [studies, next_cursor]
      properties:
        studies:
          type: array
          items:
            $ref: '#/components/schemas/StudySummary'
        next_cursor:
          type: [string, 'null']
    ChainSpec:
      type: object
      required: [steps]
      additionalProperties: false
      properties:
        scene:
          type: object
          description: The base scene (as for POST /v1/jobs); default the default scene, or with `from` the parent's scene.
        steps:
          type: array
          minItems: 1
          maxItems: 1000
          items:
            type: object
            description: Field path (`params.kappa_c`, `effects.head`, ...) to value; may be empty (a step that changes nothing).
            additionalProperties: true
        from:
          oneOf:
            - $ref: '#/components/schemas/Key'
            - type: 'null'
          description: The cache key of a stored result (status ok) that step 0 continues.
    ChainSummary:
      type: object
      required: [id, key, state, cancel_requested, created, finished, progress, failed_step, links]
      properties:
        id:
          type: integer
        key:
          $ref: '#/components/schemas/Key'
        state:
          type: string
          description: QUEUED (step 0 queued), RUNNING (a step active, or the next one to be submitted), COMPLETE (every step ok), NUMERICAL_ERROR or SYSTEM_ERROR (a step ended so; the chain stopped there), CANCELED.
          enum: [QUEUED, RUNNING, COMPLETE, NUMERICAL_ERROR, SYSTEM_ERROR, CANCELED]
        cancel_requested:
          type: boolean
        created:
          $ref: '#/components/schemas/Timestamp'
        finished:
          $ref: '#/components/schemas/Timestamp'
        progress:
          type: object
          required: [steps_total, steps_done, steps_submitted]
          properties:
            steps_total:
              type: integer
            steps_done:
              type: integer
              description: Leading steps COMPLETE.
            steps_submitted:
              type: integer
        failed_step:
          oneOf:
            - type: 'null'
            - type: object
              required: [index, label, key, state, error_code, result_status]
              properties:
                index:
                  type: integer
                label:
                  type: string
                key:
                  $ref: '#/components/schemas/Key'
                state:
                  $ref: '#/components/schemas/JobState'
                error_code:
                  type: [string, 'null']
                result_status:
                  type: [string, 'null']
        links:
          type: object
          properties:
            self:
              type: string
            cancel:
              type: string
    ChainStep:
      type: object
      required: [index, label, key, parent, job_id, state, error_code, result_status, result, metrics]
      properties:
        index:
          type: integer
        label:
          type: string
          description: The step's overrides, `path=value` separated by spaces.
        key:
          $ref: '#/components/schemas/Key'
        parent:
          oneOf:
            - $ref: '#/components/schemas/Key'
            - type: 'null'
          description: The key whose final state the step starts from (the previous step, or `from` for step 0); null for a fresh start.
        job_id:
          type: [integer, 'null']
          description: The job computing it; null when the result was cached when the step was submitted.
        state:
          $ref: '#/components/schemas/JobState'
        error_code:
          type: [string, 'null']
        result_status:
          type: [string, 'null']
        result:
          type: [string, 'null']
        metrics:
          type: [object, 'null']
          description: The stored result's metrics (as in GET /v1/results/{key}).
    ChainSubmitReply:
      allOf:
        - $ref: '#/components/schemas/Chain'
        - type: object
          required: [cached, deduplicated]
          properties:
            cached:
              type: boolean
              description: Every step is COMPLETE (the chain existed, or the cache held every step).
            deduplicated:
              type: boolean
              description: The chain existed and is still running.
    Chain:
      allOf:
        - $ref: '#/components/schemas/ChainSummary'
        - type: object
          properties:
            steps:
              type: array
              items:
                $ref: '#/components/schemas/ChainStep'
            spec:
              type: object
              description: The canonical chain text as JSON (from, the base scene with every default or null, each step's overrides as `path=value` strings).
    FitSpec:
      type: object
      additionalProperties: false
      description: Exactly one of `profile_csv` and `shapes_csv`.
      properties:
        profile_csv:
          type: string
          description: CSV text, header `s_um,mean_abs_kappa_per_um`; arclength strictly increasing, at least 4 rows.
        shapes_csv:
          type: string
          description: CSV text, header `frame,point,x_um,y_um`; frames increasing, points 0, 1, 2, ... per frame, at least 4 per frame.
        refine:
          type: integer
          minimum: 0
          maximum: 64
          default: 8
          description: Refinement runs at most (0 = search only).
        rounds:
          type: integer
          minimum: 1
          maximum: 10
          default: 3
        top:
          type: integer
          minimum: 0
          maximum: 1000
          default: 20
          description: Candidates in the reply (0 = all).
        l_min_um:
          type: number
          default: 30
        l_max_um:
          type: number
          default: 60
        rank:
          type: string
          enum: [ssd, rbar]
          default: ssd
        window_um:
          type: number
          default: 5
          description: Full width of the tangent-angle fit window (shapes).
        ds_um:
          type: number
          default: 1
          description: Arclength grid spacing of the profile computed from shapes.
        min_cover:
          type: number
          default: 0.5
          description: Fraction of the frames that must reach a grid point.
        step_M:
          type: number
          default: 100
          description: Refinement step in M when the best match has no neighbour on that axis.
        step_kappa_c:
          type: number
          default: 0.25
        include_no_beat:
          type: boolean
          default: false
    FitCandidate:
      type: object
      required: [rank, key, S, rho, M, kappa_c, l_um, ssd, rbar, n_used, refined]
      properties:
        rank:
          type: integer
        key:
          type: string
          pattern: '^[0-9a-f]{64}$'
        S:
          type: number
        rho:
          type: number
        M:
          type: number
        kappa_c:
          type: number
        l_um:
          type: number
          description: The flagellum length of the best match (µm).
        ssd:
          type: number
          description: Sum over the tracked points of (|κ̄_sim| − |κ̄_exp|)² (1/µm²).
        rbar:
          type: number
          description: √ssd / √Σ|κ̄_sim|² (Fig. 4 caption).
        n_used:
          type: integer
        refined:
          type: boolean
          description: The fit ran this result as a refinement run.
    FitSummary:
      type: object
      required: [id, key, state, cancel_requested, created, finished, progress, links]
      properties:
        id:
          type: integer
        key:
          $ref: '#/components/schemas/Key'
        state:
          $ref: '#/components/schemas/JobState'
        cancel_requested:
          type: boolean
        created:
          $ref: '#/components/schemas/Timestamp'
        finished:
          $ref: '#/components/schemas/Timestamp'
        progress:
          type: object
          required: [runs_submitted, done, failed, queued, running, cached]
          properties:
            runs_submitted:
              type: integer
              description: Refinement runs queued so far (all rounds).
            done:
              type: integer
              description: Runs COMPLETE.
            failed:
              type: integer
              description: Runs ended NUMERICAL_ERROR, SYSTEM_ERROR or CANCELED.
            queued:
              type: integer
            running:
              type: integer
            cached:
              type: integer
              description: Runs answered from the cache when they were queued.
        links:
          type: object
          properties:
            self:
              type: string
            cancel:
              type: string
            ranking_csv:
              type: string
            profile_svg:
              type: string
            waveforms_svg:
              type: string
    FitPage:
      type: object
      required: [fits, next_cursor]
      properties:
        fits:
          type: array
          items:
            $ref: '#/components/schemas/FitSummary'
        next_cursor:
          type: [string, 'null']
    Fit:
      allOf:
        - $ref: '#/components/schemas/FitSummary'
        - type: object
          required: [progress, refinement, rank, l_range_um, tracked, searched, candidates]
          properties:
            progress:
              type: object
              required: [round, rounds_max, runs, budget]
              properties:
                round:
                  type: integer
                  description: Rounds planned so far.
                rounds_max:
                  type: integer
                runs:
                  type: integer
                  description: Refinement runs whose round has been collected.
                budget:
                  type: integer
            refinement:
              type: object
              required: [budget, runs, failed, cached, rounds, jobs, stopped]
              properties:
                budget:
                  type: integer
                runs:
                  type: integer
                failed:
                  type: integer
                  description: Collected runs without a stored result (failed or canceled).
                cached:
                  type: integer
                  description: Neighbours the cache already held, not run again.
                rounds:
                  type: array
                  items:
                    type: object
                    required: [round, step_M, step_kappa_c, runs]
                    properties:
                      round:
                        type: integer
                      step_M:
                        type: number
                      step_kappa_c:
                        type: number
                      runs:
                        type: integer
                jobs:
                  type: array
                  description: Every refinement run, in the order queued.
                  items:
                    type: object
                    required: [round, M, kappa_c, label, key, job_id, state, error_code, result_status, result]
                    properties:
                      round:
                        type: integer
                      M:
                        type: number
                      kappa_c:
                        type: number
                      label:
                        type: string
                      key:
                        $ref: '#/components/schemas/Key'
                      job_id:
                        type: [integer, 'null']
                        description: Null when the result was cached when the run was queued.
                      state:
                        $ref: '#/components/schemas/JobState'
                      error_code:
                        type: [string, 'null']
                      result_status:
                        type: [string, 'null']
                      result:
                        type: [string, 'null']
                stopped:
                  type: [string, 'null']
            rank:
              type: string
              enum: [ssd, rbar]
            l_range_um:
              type: array
              items:
                type: number
            tracked:
              type: object
              properties:
                n:
                  type: integer
                s_min_um:
                  type: number
                s_max_um:
                  type: number
            searched:
              type: object
              description: Rows read, candidates, and rows skipped by reason (another model version, not ok, no beat, no fit, bad rows).
            candidates:
              type: array
              items:
                $ref: '#/components/schemas/FitCandidate'
            curvature:
              type: object
              description: For a fit of shapes, how the curvature was computed.
    ChainPage:
      type: object
      required: [chains, next_cursor]
      properties:
        chains:
          type: array
          items:
            $ref: '#/components/schemas/ChainSummary'
        next_cursor:
          type: [string, 'null']
    Health:
      type: object
      required: [status, workers, busy, queue_length, queue_max]
      properties:
        status:
          type: string
          enum: [ok, stopping]
        workers:
          type: integer
        busy:
          type: integer
        queue_length:
          type: integer
        queue_max:
          type: integer
    Fields:
      type: object
      required: [fields]
      properties:
        fields:
          type: array
          items:
            $ref: '#/components/schemas/Field'
    Field:
      type: object
      description: One scalar scene field (docs/scene.md).
      required: [path, type, default, unit, doc]
      properties:
        path:
          type: string
          description: The field's JSON path in a scene, "params.S".
          examples: [params.S]
        type:
          type: string
          enum: [real, count, enum, bool]
        default:
          description: The value a scene that leaves the field out is given (a number, an enum name or a boolean, by type).
          type: [number, string, boolean]
        min:
          type: number
          description: Lower end of the valid range (real and count fields).
        max:
          type: number
          description: Upper end of the valid range, included (real and count fields).
        min_open:
          type: boolean
          description: Whether min itself is excluded (real and count fields).
        values:
          type: array
          description: The accepted names, in order (enum fields).
          items:
            type: string
        unit:
          type: string
          description: The unit ("dimensionless", "tau_d", "s", ...), or "" for an enum or boolean.
        doc:
          type: string
          description: One sentence of meaning.
    Version:
      type: object
      required: [version, model_version, build, schema_version, api]
      properties:
        version:
          type: string
        model_version:
          type: integer
        build:
          type: string
        schema_version:
          type: integer
        api:
          type: string
