# PostgreSQL 15 for tof-server's calibration store, from Debian 12's own
# `postgresql` package on the same base as deploy/Dockerfile.
#
# Build from the repository root:
#   docker build -t tof-postgres:15 -f deploy/postgres/Dockerfile .
# On machines without a registry, give a locally imported Debian 12 base:
#   podman build --format docker --build-arg BASE=localhost/debian:bookworm-slim \
#     -t localhost/tof-postgres:15 -f deploy/postgres/Dockerfile .
#
# Interface (the same as the upstream `postgres:15` image's, which can take
# its place in compose.yaml and k8s/postgres/):
#   POSTGRES_PASSWORD_FILE (or POSTGRES_PASSWORD)  superuser password, required
#       when PGDATA holds no cluster yet; used only by that first start
#   POSTGRES_USER (default postgres), POSTGRES_DB (default POSTGRES_USER)
#   PGDATA (default /var/lib/postgresql/data), PGPORT (default 5432)
#   POSTGRES_SSL_CERT_FILE + POSTGRES_SSL_KEY_FILE  optional: when both files
#       exist the server also accepts TLS (clients choose it with sslmode=)
# Runs as uid/gid 999 (`postgres`), the upstream image's ids, so one
# runAsUser / fsGroup fits either image.

ARG BASE=debian:bookworm-slim
FROM ${BASE}
ARG DEBIAN_FRONTEND=noninteractive
ARG PG_MAJOR=15
# The user first, so the package adopts the fixed ids; no default cluster:
# the entrypoint runs initdb into PGDATA on first start.
RUN groupadd --system --gid 999 postgres \
 && useradd --system --uid 999 --gid postgres --home-dir /var/lib/postgresql \
      --no-create-home --shell /bin/bash postgres \
 && apt-get update \
 && apt-get install -y --no-install-recommends postgresql-common \
 && sed -ri 's/^#?\s*create_main_cluster\s*=.*/create_main_cluster = false/' \
      /etc/postgresql-common/createcluster.conf \
 && grep -qx 'create_main_cluster = false' /etc/postgresql-common/createcluster.conf \
 && apt-get install -y --no-install-recommends "postgresql-${PG_MAJOR}" \
 && apt-get clean && rm -rf /var/lib/apt/lists/* \
 && test -z "$(ls -A /etc/postgresql)" \
 && install -d -o postgres -g postgres -m 0700 /var/lib/postgresql/data \
 && install -d -o postgres -g postgres -m 2775 /var/run/postgresql
ENV PATH=/usr/lib/postgresql/${PG_MAJOR}/bin:$PATH \
    PGDATA=/var/lib/postgresql/data \
    PGPORT=5432
COPY deploy/postgres/entrypoint.sh /usr/local/bin/tof-postgres-entrypoint
RUN chmod 0755 /usr/local/bin/tof-postgres-entrypoint \
 && postgres --version && initdb --version && pg_isready --version

USER 999:999
WORKDIR /var/lib/postgresql
EXPOSE 5432
VOLUME ["/var/lib/postgresql/data"]
# TCP, not the socket: the first start's initdb phase listens on a private
# socket only, so the check passes once the database is created and served.
HEALTHCHECK --interval=5s --timeout=3s --start-period=30s --retries=5 \
  CMD pg_isready -q -h 127.0.0.1 -p "$PGPORT" || exit 1
# Fast shutdown: SIGTERM (smart) would wait for tof-server's long-lived
# LISTEN connections to close.
STOPSIGNAL SIGINT
ENTRYPOINT ["tof-postgres-entrypoint"]
CMD ["postgres"]
