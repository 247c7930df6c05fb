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
    ("k8s/deployment.yaml", "claimName: tof-calibrations", "claimName: calibrations",
     "--calibration-dir is a mounted PersistentVolumeClaim that exists"),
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
    ("k8s/pvc.yaml", "    - ReadWriteMany", "    - ReadWriteOnce", "PVC is ReadWriteMany"),
    ("k8s/overlays/mtls/deployment-mtls.yaml", "/spec/template/spec/volumes/2/secret/optional",
     "/spec/template/spec/volumes/1/secret/optional", "mtls/kustomization.yaml: Deployment patch applies"),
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
    ("compose.yaml", "      - ./prometheus:/etc/prometheus:ro", "      - ./prom:/etc/prometheus:ro",
     "prometheus --config.file is a mounted file of deploy/"),
    ("compose.yaml", '    ports:\n      - "9090:9090"', '    portz:\n      - "9090:9090"',
     "docker-compose config -q (Compose schema)", "schema"),
    ("compose.yaml", '      - "9464:9464"', '      - "9465:9465"',
     "tof-server publishes its gRPC and metrics ports"),
    ("prometheus/prometheus.yml", '"tof-server:9464"', '"tof:9464"',
     "Prometheus scrapes tof-server:<metrics port>"),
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
