#!/usr/bin/env python3
"""Proves deploy/validate.py catches real mistakes.

Copies deploy/ (and the build context's .dockerignore) into a temporary
folder, checks that the unmodified copy validates, then applies one seeded
defect at a time and requires validate.py to exit 1 naming the check that
should catch it. Usage: validate_mutations.py <repo root>
"""

import concurrent.futures
import os
import shutil
import subprocess
import sys
import tempfile

# (file under deploy/, text to find, replacement, failing check it must name
#  [, "all": replace every occurrence | "schema": needs docker-compose's check])
MUTATIONS = [
    ("k8s/deployment.yaml", "readinessProbe:\n            grpc:\n              port: 50051",
     "readinessProbe:\n            grpc:\n              port: 8080",
     "readinessProbe is a native gRPC probe on the grpc port"),
    ("k8s/deployment.yaml", "livenessProbe:\n            grpc:\n              port: 50051",
     "livenessProbe:\n            httpGet:\n              port: 50051",
     "livenessProbe is a native gRPC probe on the grpc port"),
    ("k8s/deployment.yaml", '            limits:\n              cpu: "2"\n              memory: 1Gi\n', "",
     "resource requests and limits for cpu and memory"),
    ("k8s/deployment.yaml", "--workers=2", "--workers=8", "--workers no more than the CPU limit"),
    ("k8s/deployment.yaml", "secretName: tof-server-token", "secretName: tof-token",
     "secret volume token -> Secret tof-token documented"),
    ("k8s/deployment.yaml", "--calibration-store-file=/etc/tof/calibration-store/dsn",
     "--calibration-dir=/var/lib/tof/calibrations", "Deployment: names its calibration store"),
    ("k8s/deployment.yaml", "--calibration-store-file=/etc/tof/calibration-store/dsn",
     "--calibration-store-file=/etc/tof/calibration-store/url",
     "the calibration store's DSN comes from a documented Secret key"),
    ("k8s/deployment.yaml", "secretName: tof-calibration-store", "secretName: tof-calibration",
     "secret volume calibration-store -> Secret tof-calibration documented"),
    ("k8s/deployment.yaml", "            - --log-level=info\n",
     "            - --log-level=info\n            - --calibration-store=postgresql://tof:hunter2@tof-postgres/tof\n",
     "no password in any command line"),
    ("k8s/deployment.yaml", "        - name: tmp\n          emptyDir:\n            sizeLimit: 64Mi",
     "        - name: tmp\n          persistentVolumeClaim:\n            claimName: tof-calibrations",
     "the Deployment mounts no PersistentVolumeClaim"),
    ("k8s/deployment.yaml", "--metrics-listen=0.0.0.0:9464", "--metrics-listen=0.0.0.0:9000",
     "--metrics-listen on the metrics port"),
    ("k8s/deployment.yaml", "runAsUser: 10001", "runAsUser: 0", "pod runs as non-root uid 10001"),
    ("k8s/deployment.yaml", "terminationGracePeriodSeconds: 40", "terminationGracePeriodSeconds: 20",
     "terminationGracePeriodSeconds > preStop + --grace-period-s"),
    ("k8s/service.yaml", "  clusterIP: None\n", "", "a headless Service (clusterIP: None)"),
    ("k8s/service.yaml", "    app.kubernetes.io/name: tof-server\n  ports:",
     "    app.kubernetes.io/name: tof\n  ports:", "Service selects the server pods"),
    ("k8s/hpa.yaml", "    kind: Deployment\n    name: tof-server", "    kind: Deployment\n    name: tof",
     "HPA targets the Deployment"),
    ("k8s/hpa.yaml", "  minReplicas: 2", "  minReplicas: 20", "1 <= minReplicas <= maxReplicas"),
    ("k8s/hpa.yaml", "      periodSeconds: 120\n", "      periodSeconds: 120\n  bad: [unclosed\n",
     "k8s/hpa.yaml parses"),
    ("k8s/networkpolicy.yaml", "        - port: 9464", "        - port: 9465",
     "NetworkPolicy admits the grpc and metrics ports"),
    ("k8s/kustomization.yaml", "  - pdb.yaml\n", "", "every manifest is listed in the kustomization"),
    ("k8s/networkpolicy.yaml", "        - port: 5432", "        - port: 5433",
     "tof-server egress admits the postgres pods on the database port"),
    ("k8s/kustomization.yaml", "  - postgres\n", "  - database\n", "kustomization resources exist"),
    ("k8s/kustomization.yaml", "  - name: tof-postgres\n", "  - name: postgres\n",
     "kustomization images: rewrites the tof-server image (and tof-postgres only)"),
    ("k8s/postgres/kustomization.yaml", "  - networkpolicy.yaml\n", "",
     "every manifest is listed in the kustomization (k8s/postgres)"),
    ("k8s/postgres/service.yaml", "      port: 5432", "      port: 5433",
     "postgres Service port targets the container's postgres port"),
    ("k8s/postgres/statefulset.yaml",
     '          readinessProbe:\n            exec:\n              command: [pg_isready, -q, -h, 127.0.0.1, -p, "5432"]',
     "          readinessProbe:\n            tcpSocket:\n              port: 5432",
     "postgres readinessProbe runs pg_isready on the postgres port"),
    ("k8s/postgres/statefulset.yaml", "runAsUser: 999", "runAsUser: 0", "postgres pod runs as non-root uid 999"),
    ("k8s/postgres/statefulset.yaml", "serviceName: tof-postgres", "serviceName: postgres",
     "StatefulSet serviceName is a headless Service selecting its pods"),
    ("k8s/postgres/statefulset.yaml",
     "            - name: POSTGRES_PASSWORD_FILE\n              value: /etc/postgresql/secret/password",
     "            - name: POSTGRES_PASSWORD\n              value: hunter2",
     "postgres password comes from a documented Secret key"),
    ("k8s/postgres/statefulset.yaml", "              value: /var/lib/postgresql/data/pgdata",
     "              value: /var/lib/postgresql/data", "PGDATA is a subdirectory of a volumeClaimTemplate's mount"),
    ("k8s/postgres/statefulset.yaml", '            - name: PGPORT\n              value: "5432"',
     '            - name: PGPORT\n              value: "5433"', "postgres PGPORT agrees with the container port"),
    ("k8s/postgres/statefulset.yaml", "-m fast -w -t 50 stop", "-w -t 50 stop", "postgres preStop stops fast"),
    ("k8s/postgres/statefulset.yaml", "            - name: run\n              mountPath: /var/run/postgresql\n", "",
     "postgres read-only root file system has writable /tmp and /var/run/postgresql"),
    ("k8s/postgres/networkpolicy.yaml",
     "        - podSelector:\n            matchLabels:\n              app.kubernetes.io/name: tof-server",
     "        - namespaceSelector: {}", "postgres ingress only from the tof-server pods"),
    ("k8s/secrets.example.yaml", '  dsn: "host=', '  url: "host=',
     "the calibration store's DSN comes from a documented Secret key"),
    ("k8s/secrets.example.yaml", "host=tof-postgres.tof.svc port=5432 dbname=tof user=tof password=<",
     "host=tof-postgres.tof.svc port=5433 dbname=tof user=tof password=<",
     "the documented DSN's port is the postgres Service's and container's port"),
    ("k8s/secrets.example.yaml", "host=tof-postgres.tof.svc port=5432 dbname=tof user=tof password=<",
     "host=postgres.tof.svc port=5432 dbname=tof user=tof password=<",
     "the documented DSN's host is the postgres Service"),
    ("k8s/secrets.example.yaml", '  password: "<one line', '  pw: "<one line',
     "postgres password comes from a documented Secret key"),
    ("k8s/overlays/mtls/deployment-mtls.yaml", "/spec/template/spec/volumes/2/secret/optional",
     "/spec/template/spec/volumes/1/secret/optional", "mtls/kustomization.yaml: Deployment patch applies"),
    ("k8s/overlays/mtls/deployment-mtls.yaml", "  value: --tls-client-ca=/etc/tof/tls/ca.crt\n",
     "  value: --tls-client-ca=/etc/tof/tls/ca.crt\n- op: add\n  path: /spec/template/spec/containers/0/args/-\n"
     "  value: --calibration-store=host=db password=hunter2\n",
     "no password in any command line"),
    ("k8s/overlays/mtls/deployment-mtls.yaml", "--tls-key=/etc/tof/probe-tls/tls.key,\n                --tls-server-name=tof-server.tof.svc, --deadline-s=2]\n    periodSeconds: 5",
     "--tls-key=/tmp/tls.key,\n                --tls-server-name=tof-server.tof.svc, --deadline-s=2]\n    periodSeconds: 5",
     "readinessProbe runs tof-client health over TLS"),
    ("Dockerfile", "libpng16-16 zlib1g", "libpng-dev zlib1g", "runtime stage installs no -dev packages"),
    ("Dockerfile", "USER 10001:10001", "USER root", "runtime runs as a non-root USER"),
    ("Dockerfile", 'CMD tof-client health --target "$TOF_HEALTH_TARGET" || exit 1', "CMD true",
     "HEALTHCHECK runs tof-client health"),
    ("Dockerfile", "EXPOSE 50051 9464", "EXPOSE 50051", "EXPOSE 50051 (gRPC) and 9464 (metrics)"),
    ("Dockerfile", "FROM ${BASE} AS runtime", "FROM debian:bookworm AS runtime",
     "every stage starts FROM ${BASE}"),
    ("Dockerfile", "nlohmann-json3-dev libpq-dev", "nlohmann-json3-dev",
     "build stage installs libpq-dev"),
    ("Dockerfile", "zlib1g libpq5 ca-certificates", "zlib1g ca-certificates", "runtime stage installs libpq5"),
    ("Dockerfile", '"--calibration-store", "dir:/var/lib/tof/calibrations"',
     '"--calibration-dir", "/var/lib/tof/calibrations"', "default CMD keeps calibrations in the volume"),
    ("postgres/Dockerfile", "USER 999:999", "USER 0", "postgres image runs as a non-root numeric USER"),
    ("postgres/Dockerfile", 'CMD pg_isready -q -h 127.0.0.1 -p "$PGPORT" || exit 1', "CMD true",
     "postgres image HEALTHCHECK runs pg_isready"),
    ("postgres/Dockerfile", "STOPSIGNAL SIGINT", "STOPSIGNAL SIGTERM", "postgres image stops with SIGINT"),
    ("postgres/Dockerfile", '"postgresql-${PG_MAJOR}"', '"postgresql-client-${PG_MAJOR}"',
     "postgres image installs Debian's postgresql (15) package"),
    ("postgres/Dockerfile", "FROM ${BASE}", "FROM debian:bookworm-slim", "postgres image: FROM ${BASE}"),
    ("postgres/Dockerfile", "COPY deploy/postgres/entrypoint.sh", "COPY deploy/postgres/docker-entrypoint.sh",
     "postgres image's ENTRYPOINT is a script COPYed from a file that exists"),
    ("postgres/entrypoint.sh", "  init_cluster\nfi\n", "  init_cluster\n",
     "deploy/postgres/entrypoint.sh passes bash -n"),
    ("compose.yaml", "      - ./prometheus:/etc/prometheus:ro", "      - ./prom:/etc/prometheus:ro",
     "prometheus --config.file is a mounted file of deploy/"),
    ("compose.yaml", '    ports:\n      - "9090:9090"', '    portz:\n      - "9090:9090"',
     "docker-compose config -q (Compose schema)", "schema"),
    ("compose.yaml", '      - "9464:9464"', '      - "9465:9465"',
     "tof-server-1 publishes its gRPC and metrics ports"),
    ("compose.yaml", '      - "50052:50051"', '      - "50051:50051"', "tof-server replicas publish distinct host ports"),
    ("compose.yaml", '  tof-server-2:\n    <<: *tof-server\n', '  tof-server-2:\n    image: tof:latest\n',
     "two or more tof-server replicas"),
    ("compose.yaml", "      condition: service_healthy", "      condition: service_started",
     "waits for postgres to be healthy"),
    ("compose.yaml", "postgresql://tof@postgres:5432/tof", "postgresql://tof:hunter2@postgres:5432/tof",
     "no password in any command line"),
    ("compose.yaml", "postgresql://tof@postgres:5432/tof", "postgresql://tof@postgres:5433/tof",
     "tof-server-1: the DSN's host and port are the postgres service's"),
    ("compose.yaml", "      POSTGRES_DB: tof\n", "      POSTGRES_DB: calibrations\n",
     "the DSN's user and dbname are postgres' POSTGRES_USER and POSTGRES_DB"),
    ("compose.yaml", "    PGPASSWORD: ${TOF_POSTGRES_PASSWORD:?", "    PGPASSWORD: hunter2 # ",
     "PGPASSWORD is interpolated from the environment"),
    ("compose.yaml", "      POSTGRES_PASSWORD: ${TOF_POSTGRES_PASSWORD:?", "      POSTGRES_PASSWORD: ${TOF_PG_PASSWORD:?",
     "PGPASSWORD and postgres' POSTGRES_PASSWORD are the same variable"),
    ("compose.yaml", "      POSTGRES_PASSWORD: ${TOF_POSTGRES_PASSWORD:?", "      POSTGRES_PASSWORD: hunter2 # ",
     "postgres password is interpolated from the environment"),
    ("compose.yaml", "      - postgres-data:/var/lib/postgresql/data", "      - postgres-data:/data",
     "postgres data volume holds PGDATA"),
    ("compose.yaml", '      test: ["CMD", "pg_isready"', '      test: ["CMD", "true"',
     "postgres healthcheck runs pg_isready"),
    ("compose.yaml", "      dockerfile: deploy/postgres/Dockerfile", "      dockerfile: deploy/postgres/Containerfile",
     "postgres builds deploy/postgres/Dockerfile"),
    (".gitignore", ".env\n", "", "deploy/.gitignore keeps .env"),
    ("prometheus/prometheus.yml", '"tof-server-2:9464"', '"tof-server-3:9464"',
     "Prometheus scrapes every tof-server replica"),
    ("prometheus/alerts.yml", 'expr: up{job="tof-server"} == 0', 'expr: up{job="tof-server" == 0',
     "promtool check config prometheus.yml"),
    ("prometheus/alerts.yml", "[5m])), 1e-9) > 0.05", "[5m])), 1e-9) > 0.5",
     "promtool test rules alerts_test.yml"),
    ("grafana/provisioning/datasources/prometheus.yaml", "url: http://prometheus:9090",
     "url: http://prom:9090", "Grafana data source points at the prometheus service"),
    ("grafana/provisioning/dashboards/tof.yaml", "path: /var/lib/grafana/dashboards",
     "path: /var/lib/grafana/dash", "dashboard provider path equals the compose mount"),
    ("grafana/dashboards/tof.json", "sum(tof_frames_in_flight{", "sum(tof_frames_inflight{",
     "every metric named is one the server exports"),
    ("grafana/dashboards/tof.json", "histogram_quantile(0.99,", "histogram_quantile(0.9,",
     "has a stage latency p99 panel", "all"),
    ("grafana/dashboards/tof.json", '"panels": [\n    {\n      "id": 1,', '"panels": [\n    {\n      "id": 2,',
     "panel ids unique"),
    ("grafana/dashboards/tof.json", '"uid": "tof-reconstruction"', '"uid": "tof-reconstruction",,',
     "grafana/dashboards/tof.json parses"),
]


def run_validate(root, deploy, schema=True):
    cmd = [sys.executable, os.path.join(root, "deploy", "validate.py"),
           "--deploy-dir", deploy, "--require-tools"]
    if not schema:
        cmd.append("--skip-compose-schema")
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    return r.returncode, r.stdout + r.stderr


def try_mutation(root, tmp_root, index, mutation):
    """Applies one mutation to a fresh copy; returns (caught, report lines)."""
    path, old, new, expect = mutation[:4]
    mode = mutation[4] if len(mutation) > 4 else ""
    base = os.path.join(tmp_root, f"m{index}")
    dst = os.path.join(base, "deploy")
    shutil.copytree(os.path.join(root, "deploy"), dst,
                    ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(os.path.join(root, ".dockerignore"), base)
    f = os.path.join(dst, path)
    if not os.path.isfile(f):
        return False, [f"FAIL  {path}: no such file to mutate"]
    with open(f, encoding="utf-8") as fh:
        text = fh.read()
    n = text.count(old)
    if n == 0 or (n > 1 and mode != "all"):
        return False, [f"FAIL  {path}: the text to mutate occurs {n} times: {old!r}"]
    with open(f, "w", encoding="utf-8") as fh:
        fh.write(text.replace(old, new))
    rc, out = run_validate(root, dst, schema=(mode == "schema"))
    failed_lines = [ln for ln in out.splitlines() if ln.startswith("  failed: ")]
    caught = rc == 1 and any(expect in ln for ln in failed_lines) and "Traceback" not in out
    lines = [f"{'ok  ' if caught else 'FAIL'}  {path}: {old.strip()[:40]!r} -> caught by '{expect}'"]
    if not caught:
        lines.append(f"      exit {rc}; failed checks: {failed_lines or out[-2000:]}")
    return caught, lines


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    root = os.path.abspath(sys.argv[1])
    failures = 0
    with tempfile.TemporaryDirectory(prefix="tof-deploy-mut-") as tmp:
        rc, out = run_validate(root, os.path.join(root, "deploy"))
        if rc != 0:
            print("the unmodified deploy/ does not validate:\n" + out)
            return 1
        print("baseline: the unmodified deploy/ validates")
        # Two at a time: each run is a separate validate.py process.
        with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
            results = list(pool.map(lambda im: try_mutation(root, tmp, *im), enumerate(MUTATIONS)))
        for caught, lines in results:
            print("\n".join(lines))
            failures += 0 if caught else 1
    print(f"mutations: {len(MUTATIONS) - failures} of {len(MUTATIONS)} caught")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
