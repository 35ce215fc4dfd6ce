//! Several trilab replicas on one PostgreSQL database (`TRILAB_TEST_DATABASE_URL`, started
//! by `scripts/ci-postgres.sh` in CI): jobs seen from every replica, sharded sweeps finished
//! by the survivors of a SIGKILL with the single-process result, a sweep on a dataset
//! uploaded to another replica, and a database restart.

#[allow(clippy::collapsible_if)]
mod common;

#[path = "scale_out/database_restart.rs"]
mod database_restart;
#[path = "scale_out/replicas.rs"]
mod replicas;
