#!/bin/bash
# Entrypoint of deploy/postgres/Dockerfile.
#
# `postgres [ARGS]` (the default; ARGS starting with '-' alone mean the same):
# when PGDATA holds no cluster, initdb creates one whose superuser is
# POSTGRES_USER with the password from POSTGRES_PASSWORD_FILE (or
# POSTGRES_PASSWORD), password (scram-sha-256) authentication on the socket
# and on TCP from any address, and the database POSTGRES_DB; then PostgreSQL
# runs in the foreground on PGPORT on every interface. An existing cluster is
# started as it is: the password variables only matter for the first start.
# With POSTGRES_SSL_CERT_FILE and POSTGRES_SSL_KEY_FILE both present the
# server also offers TLS. Any other command is run as given.
set -Eeuo pipefail

log() { echo "tof-postgres: $*" >&2; }
die() { log "$*"; exit 1; }

if [[ $# -eq 0 || "${1:0:1}" == "-" ]]; then
  set -- postgres "$@"
fi
[[ "$1" == postgres ]] || exec "$@"

[[ $(id -u) -ne 0 ]] || die "runs as the postgres user (uid 999), not as root"
: "${PGDATA:=/var/lib/postgresql/data}" "${PGPORT:=5432}"
POSTGRES_USER=${POSTGRES_USER:-postgres}
POSTGRES_DB=${POSTGRES_DB:-$POSTGRES_USER}
export PGDATA PGPORT

password() {
  if [[ -n "${POSTGRES_PASSWORD_FILE:-}" ]]; then
    [[ -r "$POSTGRES_PASSWORD_FILE" ]] || die "POSTGRES_PASSWORD_FILE=$POSTGRES_PASSWORD_FILE is not readable"
    local pw
    pw=$(<"$POSTGRES_PASSWORD_FILE")
    printf '%s' "$pw"
  else
    printf '%s' "${POSTGRES_PASSWORD:-}"
  fi
}

init_cluster() {
  local pw sock
  pw=$(password)
  [[ -n "$pw" ]] || die "no cluster in $PGDATA yet and no password: set POSTGRES_PASSWORD_FILE (or POSTGRES_PASSWORD)"
  [[ "$pw" != *$'\n'* ]] || die "the password must be one line"
  log "initdb in $PGDATA (superuser $POSTGRES_USER, database $POSTGRES_DB)"
  initdb -D "$PGDATA" -U "$POSTGRES_USER" --pwfile=<(printf '%s\n' "$pw") \
    -E UTF8 --locale=C.UTF-8 --auth-local=scram-sha-256 --auth-host=scram-sha-256 >/dev/null
  cat > "$PGDATA/pg_hba.conf" <<'HBA'
# Written by tof-postgres-entrypoint: passwords (scram-sha-256) everywhere.
# TYPE  DATABASE  USER  ADDRESS  METHOD
local   all       all            scram-sha-256
host    all       all   all      scram-sha-256
HBA
  cat >> "$PGDATA/postgresql.conf" <<'CONF'

# tof-postgres-entrypoint
listen_addresses = '*'
password_encryption = scram-sha-256
CONF
  # Created and served on a private socket only, so that nothing (the TCP
  # health check included) sees the server before the database exists.
  sock=$(mktemp -d)
  pg_ctl -D "$PGDATA" -w -s -o "-c listen_addresses='' -k $sock" start
  if [[ "$POSTGRES_DB" != postgres ]]; then
    PGPASSWORD=$pw psql -X -q -v ON_ERROR_STOP=1 -h "$sock" -U "$POSTGRES_USER" -d postgres \
      --set db="$POSTGRES_DB" <<'SQL'
CREATE DATABASE :"db";
SQL
  fi
  pg_ctl -D "$PGDATA" -w -s -m fast stop
  rmdir "$sock"
}

mkdir -p "$PGDATA"
[[ -w "$PGDATA" ]] || die "$PGDATA is not writable by uid $(id -u)"
chmod 0700 "$PGDATA" 2>/dev/null || true
if [[ ! -s "$PGDATA/PG_VERSION" ]]; then
  [[ -z "$(ls -A "$PGDATA")" ]] ||
    die "$PGDATA is neither empty nor a cluster (a volume's root with lost+found? set PGDATA to a subdirectory)"
  init_cluster
fi
unset POSTGRES_PASSWORD

shift
if [[ -n "${POSTGRES_SSL_CERT_FILE:-}" && -n "${POSTGRES_SSL_KEY_FILE:-}" &&
      -r "$POSTGRES_SSL_CERT_FILE" && -r "$POSTGRES_SSL_KEY_FILE" ]]; then
  log "TLS on (certificate $POSTGRES_SSL_CERT_FILE)"
  set -- -c ssl=on -c "ssl_cert_file=$POSTGRES_SSL_CERT_FILE" -c "ssl_key_file=$POSTGRES_SSL_KEY_FILE" "$@"
fi
exec postgres "$@"
