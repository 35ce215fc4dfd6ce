-- Datasets uploaded with POST /v1/datasets, read by every replica (a real_reconstruction
-- job may name one). The texts are kept exactly as written, like job results: the
-- description (a JSON document shown by listings) and the dataset format's two files.
CREATE TABLE datasets (
    id           text        PRIMARY KEY,
    created_at   timestamptz NOT NULL,
    description  text        NOT NULL,
    dataset_json text        NOT NULL,
    tracks_json  text        NOT NULL
);

-- Tracks are large and mostly float digits (see the uncompressed results): out of line,
-- uncompressed.
ALTER TABLE datasets ALTER COLUMN tracks_json SET STORAGE EXTERNAL;
