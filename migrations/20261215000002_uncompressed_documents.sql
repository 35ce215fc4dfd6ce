-- Results and shard outputs are stored out of line and uncompressed (STORAGE EXTERNAL).
-- They are large (a fig3 sweep of 150 000 trials is a 32 MB result and 30 outputs of about
-- 1 MB) and mostly float digits, which PostgreSQL's default compression (pglz) shrinks by
-- only about 30% at about 5 s per 32 MB on one core, in the transaction that stores the
-- result; lz4 saves even less (about 14%). Uncompressed they take as much room as in the
-- file store. Only values written from now on are affected; older ones stay readable.
ALTER TABLE jobs ALTER COLUMN result SET STORAGE EXTERNAL;
ALTER TABLE job_shards ALTER COLUMN output SET STORAGE EXTERNAL;
