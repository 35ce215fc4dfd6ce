-- The PostgreSQL job store: jobs with their input, result and figures, and the shards of
-- sharded jobs (experiment sweeps). Every replica reads and writes these tables; work is
-- claimed with FOR UPDATE SKIP LOCKED and held by a lease the owner renews.

CREATE TABLE jobs (
    id               uuid PRIMARY KEY,
    kind             text        NOT NULL,
    status           text        NOT NULL
        CHECK (status IN ('queued', 'running', 'succeeded', 'failed', 'cancelled')),
    progress_done    bigint      NOT NULL DEFAULT 0,
    progress_total   bigint      NOT NULL DEFAULT 0,
    created_at       timestamptz NOT NULL,
    started_at       timestamptz,
    finished_at      timestamptz,
    error            text,
    figures          text[]      NOT NULL DEFAULT '{}',
    attempts         integer     NOT NULL DEFAULT 0,
    -- The submitted input document (queryable: `input->>'kind'`).
    input            jsonb       NOT NULL,
    -- The result document exactly as serialised (served byte for byte; JSONB would reorder
    -- keys and drop the sign of -0.0). Query it with `result::jsonb`.
    result           text,
    -- True for jobs split into rows of job_shards (their lease is used only for assembly).
    sharded          boolean     NOT NULL DEFAULT false,
    cancel_requested boolean     NOT NULL DEFAULT false,
    lease_owner      uuid,
    lease_expires_at timestamptz
);

CREATE INDEX jobs_newest_first ON jobs (created_at DESC, id DESC);
CREATE INDEX jobs_unfinished ON jobs (created_at, id) WHERE status IN ('queued', 'running');

CREATE TABLE job_figures (
    job_id uuid NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    name   text NOT NULL,
    svg    text NOT NULL,
    PRIMARY KEY (job_id, name)
);

CREATE TABLE job_shards (
    job_id           uuid        NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    index            integer     NOT NULL,
    -- The kind's opaque shard key and the shard's output (exact serialised JSON).
    key              jsonb       NOT NULL,
    status           text        NOT NULL DEFAULT 'queued'
        CHECK (status IN ('queued', 'running', 'done')),
    -- Work units of this shard done so far (the job's progress is their sum).
    done             bigint      NOT NULL DEFAULT 0,
    output           text,
    attempts         integer     NOT NULL DEFAULT 0,
    lease_owner      uuid,
    lease_expires_at timestamptz,
    PRIMARY KEY (job_id, index)
);

CREATE INDEX job_shards_open ON job_shards (job_id, index) WHERE status <> 'done';
