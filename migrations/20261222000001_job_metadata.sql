-- A job's name and labels (key to value, filtered with `labels @>`), the id of the request
-- that submitted it, the stage its run last named, and its completion notification: the
-- whole notification as JSON (URL, signing secret, attempts) and, for the deliverer's
-- queries, its state and when its next attempt is due.
ALTER TABLE jobs
    ADD COLUMN name           text,
    ADD COLUMN labels         jsonb NOT NULL DEFAULT '{}',
    ADD COLUMN request_id     text,
    ADD COLUMN progress_stage text,
    ADD COLUMN notify         jsonb,
    ADD COLUMN notify_state   text
        CHECK (notify_state IN ('pending', 'delivered', 'failed')),
    ADD COLUMN notify_due_at  timestamptz,
    ADD CONSTRAINT jobs_notify_whole CHECK ((notify IS NULL) = (notify_state IS NULL));

CREATE INDEX jobs_labels ON jobs USING gin (labels jsonb_path_ops);
CREATE INDEX jobs_notifications_due ON jobs (notify_due_at) WHERE notify_state = 'pending';
