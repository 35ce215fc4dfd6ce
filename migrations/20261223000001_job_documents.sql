-- A job's input and result as bytes with their media type (application/json,
-- application/vnd.apache.arrow.stream): what the job kind wrote, stored and read back as
-- it is, out of line and uncompressed (see the uncompressed results). Rows inserted from
-- now on have input_document and no input, and a succeeded one result_document and no
-- result; rows inserted before keep their JSONB input and text result, read as JSON. Query
-- a JSON document with `convert_from(input_document, 'UTF8')::jsonb`.
ALTER TABLE jobs
    ALTER COLUMN input DROP NOT NULL,
    ADD COLUMN input_document  bytea,
    ADD COLUMN input_type      text,
    ADD COLUMN result_document bytea,
    ADD COLUMN result_type     text,
    ADD CONSTRAINT jobs_input_present CHECK (input IS NOT NULL OR input_document IS NOT NULL),
    ADD CONSTRAINT jobs_input_typed CHECK ((input_document IS NULL) = (input_type IS NULL)),
    ADD CONSTRAINT jobs_result_typed CHECK ((result_document IS NULL) = (result_type IS NULL));

ALTER TABLE jobs ALTER COLUMN input_document SET STORAGE EXTERNAL;
ALTER TABLE jobs ALTER COLUMN result_document SET STORAGE EXTERNAL;
