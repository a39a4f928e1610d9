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
    (or a crash) loses no accepted job.

    Every error has one shape, `{"error": {"code", "message", "field"}}`. `field` names what
    was wrong: a JSON path into the scene (`params.S`, `numerics.Q`), `body` for a body that is
    not valid JSON, or the name of the query parameter, path parameter (`id`, `key`, `name`)
    or header (`Content-Type`, `Accept`, `Authorization`). Bad input is always a 4xx.

    Outside the operations below: a path that does not exist is `404` (field `path`); a known
    path with a method it does not support is `405` with an `Allow` header (field `method`).
    HEAD is accepted wherever GET is.

    When the daemon runs with `--token-file`, every operation except `GET /v1/health` needs
    `Authorization: Bearer <token>`.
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
  - name: service
    description: Health, version and metrics.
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
        default:
          $ref: '#/components/responses/Unexpected'
  /v1/results/{key}/waveform:
    get:
      operationId: getWaveform
      tags: [results]
      summary: The sampled waveform
      description: |
        JSON by default (the samples object of the result); `Accept: text/csv` gives one row
        per sample `i` and joint `j = 0..Q`: `i,t,j,s,x,y,theta,kappa,m` with `theta` the
        tangent angle of segment `j` (empty at `j = Q`) and `kappa`, `m` at interior joints
        (empty at the ends).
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
        default:
          $ref: '#/components/responses/Unexpected'
components:
  securitySchemes:
    bearer:
      type: http
      scheme: bearer
      description: The first line of the daemon's `--token-file`.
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
    NotFound:
      description: No such job, result or plot.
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
          description: Times a worker claimed the job (a restart counts).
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
              description: Stable slug of the engine status (cvode, canceled, internal, ...).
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
