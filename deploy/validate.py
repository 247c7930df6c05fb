#!/usr/bin/env python3
"""Validates the deployment files in deploy/ without a cluster or a daemon.

What it checks (each check prints one line; the exit code is 1 if any fails):
  * every YAML and JSON file under deploy/ parses;
  * Dockerfile: ARG BASE, multi-stage, no -dev packages in the runtime stage,
    non-root USER, EXPOSE of the gRPC and metrics ports, the calibration
    VOLUME, a HEALTHCHECK through `tof-client health`, ENTRYPOINT tof-server;
  * compose.yaml: the three services, ports, volumes that point at files that
    exist, the Prometheus scrape target naming the server service and its
    metrics port, Grafana's provisioning; `docker-compose config -q` (schema)
    when docker-compose is installed;
  * prometheus.yml and alerts.yml: `promtool check config` (also checks rules)
    and `promtool test rules alerts_test.yml` (the alerts fire when they should);
  * Grafana: the data source URL, the dashboard provider path matching the
    compose mount, and the dashboard (unique panel ids, every panel has a
    PromQL target, required panels present, every metric it names exists);
  * Kubernetes manifests: the Deployment (resources, native gRPC probes on the
    gRPC container port, args agreeing with the ports, non-root matching the
    image's uid, Secret and PVC references that resolve), the headless
    Service, the HPA target, the PVC, the NetworkPolicy ports, kustomization.
  * with --server-src: every metric the dashboard and alerts use is defined
    in the server's sources;
  * with --prometheus URL: every dashboard and alert expression is run
    against that live Prometheus (after substituting Grafana's variables) and
    must be accepted; with --expect-data, the throughput and latency panels
    must also return samples.

Usage: deploy/validate.py [--deploy-dir DIR] [--require-tools]
                          [--server-src DIR] [--prometheus URL [--expect-data]]
"""

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import urllib.parse
import urllib.request

import yaml

# Metric families the server exports (see server/ metrics), with the series
# suffixes a histogram adds.
HISTOGRAMS = {"tof_stage_duration_seconds", "tof_queue_wait_seconds"}
COUNTERS = {"tof_frames_total", "tof_macropixels_total", "tof_rpc_errors_total"}
GAUGES = {"tof_active_streams", "tof_frames_in_flight", "tof_calibrations",
          "tof_build_info"}
FAMILIES = HISTOGRAMS | COUNTERS | GAUGES
STAGES = {"decode", "refine", "estimate", "total"}
IMAGE_UID = 10001


def series_family(name):
    """Maps a series name (tof_x_bucket) to its metric family, or None."""
    if name in FAMILIES:
        return name
    for suffix in ("_bucket", "_count", "_sum"):
        if name.endswith(suffix) and name[: -len(suffix)] in HISTOGRAMS:
            return name[: -len(suffix)]
    return None


def metric_names(expr):
    """The tof_* series names a PromQL expression reads."""
    return set(re.findall(r"\btof_[a-z0-9_]+", expr))


def port_of(address):
    """'0.0.0.0:50051' -> 50051."""
    return int(address.rsplit(":", 1)[1])


class Checker:
    def __init__(self):
        self.passed = 0
        self.failed = []

    def check(self, ok, what, detail=""):
        if ok:
            self.passed += 1
            print(f"  ok    {what}")
        else:
            self.failed.append(what)
            print(f"  FAIL  {what}" + (f": {detail}" if detail else ""))
        return ok

    def section(self, title):
        print(f"[{title}]")


def load_yaml_docs(path):
    with open(path, encoding="utf-8") as f:
        return [d for d in yaml.safe_load_all(f) if d is not None]


def arg_value(args, flag):
    """Value of --flag=value or --flag value in an argument list, else None."""
    for i, a in enumerate(args):
        if a.startswith(flag + "="):
            return a.split("=", 1)[1]
        if a == flag and i + 1 < len(args):
            return args[i + 1]
    return None


def cpu_cores(quantity):
    q = str(quantity)
    return float(q[:-1]) / 1000 if q.endswith("m") else float(q)


def memory_bytes(quantity):
    units = {"Ki": 2**10, "Mi": 2**20, "Gi": 2**30, "Ti": 2**40,
             "k": 1e3, "M": 1e6, "G": 1e9, "T": 1e12}
    m = re.fullmatch(r"([0-9.]+)([A-Za-z]*)", str(quantity))
    if not m or (m.group(2) and m.group(2) not in units):
        raise ValueError(f"bad memory quantity {quantity!r}")
    return float(m.group(1)) * units.get(m.group(2), 1)


def labels_match(selector, labels):
    return bool(selector) and all(labels.get(k) == v for k, v in selector.items())


# ------------------------------------------------------------------ parsing
def check_parse(c, deploy_dir):
    c.section("parse every YAML and JSON file")
    parsed = {}
    for root, _, files in os.walk(deploy_dir):
        for name in sorted(files):
            path = os.path.join(root, name)
            rel = os.path.relpath(path, deploy_dir)
            try:
                if name.endswith((".yaml", ".yml")):
                    parsed[rel] = load_yaml_docs(path)
                elif name.endswith(".json"):
                    with open(path, encoding="utf-8") as f:
                        parsed[rel] = [json.load(f)]
                else:
                    continue
                c.check(bool(parsed[rel]), f"{rel} parses", "empty document")
            except (yaml.YAMLError, json.JSONDecodeError, ValueError) as e:
                c.check(False, f"{rel} parses", str(e).splitlines()[0])
    return parsed


# --------------------------------------------------------------- Dockerfile
def parse_dockerfile(path):
    """Instructions as (KEYWORD, text) with continuation lines joined."""
    out, cur = [], ""
    with open(path, encoding="utf-8") as f:
        for line in f:
            s = line.rstrip("\n")
            if not cur and (not s.strip() or s.lstrip().startswith("#")):
                continue
            if cur and s.lstrip().startswith("#"):
                continue
            if s.endswith("\\"):
                cur += s[:-1] + " "
                continue
            cur += s
            kw, _, rest = cur.strip().partition(" ")
            out.append((kw.upper(), rest.strip()))
            cur = ""
    return out


def check_dockerfile(c, deploy_dir):
    c.section("Dockerfile")
    path = os.path.join(deploy_dir, "Dockerfile")
    if not c.check(os.path.isfile(path), "deploy/Dockerfile exists"):
        return {}
    ins = parse_dockerfile(path)
    froms = [i for i, (k, _) in enumerate(ins) if k == "FROM"]
    c.check(len(froms) >= 2, "multi-stage (two or more FROM)", f"{len(froms)} FROM")
    c.check(any(k == "ARG" and v.startswith("BASE") for k, v in ins[: froms[0] if froms else 0]),
            "ARG BASE declared before the first FROM")
    c.check(all("${BASE}" in ins[i][1] or "$BASE" in ins[i][1] for i in froms),
            "every stage starts FROM ${BASE}")
    runtime = ins[froms[-1]:] if froms else []
    build = ins[froms[0]:froms[-1]] if len(froms) >= 2 else []
    installs = lambda stage: " ".join(v for k, v in stage if k == "RUN" and "apt-get install" in v)
    dev = re.findall(r"\b[\w.+-]+-dev\b", installs(runtime))
    c.check(not dev, "runtime stage installs no -dev packages", " ".join(dev))
    c.check("libgrpc++-dev" in installs(build) and "cmake" in installs(build),
            "build stage installs the compilers and -dev packages")
    c.check(any(k == "COPY" and "--from=" in v for k, v in runtime),
            "runtime stage copies the binaries from the build stage")
    users = [v for k, v in runtime if k == "USER"]
    c.check(bool(users) and users[-1].split(":")[0] not in ("0", "root"),
            "runtime runs as a non-root USER", str(users))
    c.check(bool(users) and users[-1].split(":")[0] == str(IMAGE_UID),
            f"USER is the numeric uid {IMAGE_UID} the manifests use", str(users))
    exposed = {p.split("/")[0] for k, v in runtime if k == "EXPOSE" for p in v.split()}
    c.check({"50051", "9464"} <= exposed, "EXPOSE 50051 (gRPC) and 9464 (metrics)", str(exposed))
    volumes = " ".join(v for k, v in runtime if k == "VOLUME")
    c.check("/var/lib/tof/calibrations" in volumes, "VOLUME /var/lib/tof/calibrations")
    hc = [v for k, v in runtime if k == "HEALTHCHECK"]
    c.check(bool(hc) and "tof-client health" in hc[-1], "HEALTHCHECK runs tof-client health")
    ep = [v for k, v in runtime if k == "ENTRYPOINT"]
    c.check(bool(ep) and json.loads(ep[-1])[0] == "tof-server", "ENTRYPOINT is tof-server")
    cmd = [v for k, v in runtime if k == "CMD"]
    cmd_args = json.loads(cmd[-1]) if cmd else []
    c.check(arg_value(cmd_args, "--listen") == "0.0.0.0:50051"
            and arg_value(cmd_args, "--metrics-listen") == "0.0.0.0:9464",
            "default CMD listens on 0.0.0.0:50051 and 0.0.0.0:9464", str(cmd_args))
    c.check(arg_value(cmd_args, "--calibration-dir") == "/var/lib/tof/calibrations",
            "default CMD uses the calibration volume")
    ignore = os.path.join(deploy_dir, "..", ".dockerignore")
    if c.check(os.path.isfile(ignore), ".dockerignore at the build context root"):
        with open(ignore, encoding="utf-8") as f:
            entries = {ln.strip() for ln in f if ln.strip() and not ln.startswith("#")}
        c.check({"build", "build-*", ".git"} <= entries,
                ".dockerignore excludes .git and build directories", str(entries))
    return {"cmd": cmd_args}


# ------------------------------------------------------------------ compose
def check_compose(c, deploy_dir, parsed, require_tools, schema=True):
    c.section("compose.yaml")
    docs = parsed.get("compose.yaml")
    if not c.check(bool(docs), "compose.yaml present and parsed"):
        return
    comp = docs[0]
    services = comp.get("services", {})
    c.check({"tof-server", "prometheus", "grafana"} <= set(services),
            "services tof-server, prometheus, grafana", str(sorted(services)))
    srv = services.get("tof-server", {})
    build = srv.get("build", {})
    ctx = os.path.normpath(os.path.join(deploy_dir, build.get("context", ".")))
    c.check(os.path.isfile(os.path.join(ctx, build.get("dockerfile", "Dockerfile"))),
            "tof-server build context and dockerfile resolve",
            f"{ctx} / {build.get('dockerfile')}")
    cmd = srv.get("command", [])
    grpc_port = port_of(arg_value(cmd, "--listen") or ":0")
    metrics_port = port_of(arg_value(cmd, "--metrics-listen") or ":0")
    c.check(grpc_port > 0 and metrics_port > 0, "tof-server command sets --listen and --metrics-listen")
    c.check((arg_value(cmd, "--listen") or "").startswith("0.0.0.0:"),
            "tof-server listens on all interfaces inside its container")
    published = {str(p).split(":")[-1] for p in srv.get("ports", [])}
    c.check({str(grpc_port), str(metrics_port)} <= published,
            "tof-server publishes its gRPC and metrics ports", str(published))
    hc = srv.get("healthcheck", {}).get("test", [])
    hc_text = " ".join(hc) if isinstance(hc, list) else str(hc)
    c.check("tof-client health" in hc_text and f":{grpc_port}" in hc_text,
            "tof-server healthcheck runs tof-client health on the gRPC port", hc_text)
    c.check(any(str(v).endswith(":/var/lib/tof/calibrations") for v in srv.get("volumes", [])),
            "calibrations volume mounted at /var/lib/tof/calibrations")
    grace = float(arg_value(cmd, "--grace-period-s") or 0)
    sgp = str(srv.get("stop_grace_period", "10s"))
    c.check(float(sgp.rstrip("s")) > grace, "stop_grace_period exceeds --grace-period-s",
            f"{sgp} vs {grace}")

    def host_mounts(svc):
        out = {}
        for v in services.get(svc, {}).get("volumes", []):
            parts = str(v).split(":")
            if parts[0].startswith("."):
                out[parts[1]] = os.path.normpath(os.path.join(deploy_dir, parts[0]))
        return out

    prom_mounts = host_mounts("prometheus")
    prom_cmd = services.get("prometheus", {}).get("command", [])
    conf = arg_value(prom_cmd, "--config.file") or "/etc/prometheus/prometheus.yml"
    conf_host = None
    for target, host in prom_mounts.items():
        if conf.startswith(target.rstrip("/") + "/"):
            conf_host = os.path.join(host, conf[len(target.rstrip("/")) + 1:])
        elif conf == target:
            conf_host = host
    c.check(conf_host is not None and os.path.isfile(conf_host),
            "prometheus --config.file is a mounted file of deploy/", str(conf_host))
    if conf_host and os.path.isfile(conf_host):
        prom = load_yaml_docs(conf_host)[0]
        targets = [t for job in prom.get("scrape_configs", [])
                   if job.get("job_name") == "tof-server"
                   for sc in job.get("static_configs", []) for t in sc.get("targets", [])]
        c.check(f"tof-server:{metrics_port}" in targets,
                "Prometheus scrapes tof-server:<metrics port> (the compose service)", str(targets))

    gmounts = host_mounts("grafana")
    prov = gmounts.get("/etc/grafana/provisioning")
    c.check(prov is not None and os.path.isdir(os.path.join(prov, "datasources"))
            and os.path.isdir(os.path.join(prov, "dashboards")),
            "grafana mounts provisioning/{datasources,dashboards}")
    dash_mount = [t for t, h in gmounts.items() if h.endswith(os.path.join("grafana", "dashboards"))]
    c.check(bool(dash_mount), "grafana mounts the dashboards folder")
    if prov and dash_mount:
        for rel, docs in parsed.items():
            if rel.startswith(os.path.join("grafana", "provisioning", "dashboards")):
                paths = [p.get("options", {}).get("path") for p in docs[0].get("providers", [])]
                c.check(dash_mount[0] in paths,
                        "dashboard provider path equals the compose mount", f"{paths} vs {dash_mount}")
            if rel.startswith(os.path.join("grafana", "provisioning", "datasources")):
                urls = [d.get("url") for d in docs[0].get("datasources", [])
                        if d.get("type") == "prometheus"]
                prom_port = "9090"
                c.check(f"http://prometheus:{prom_port}" in urls,
                        "Grafana data source points at the prometheus service", str(urls))

    tool = shutil.which("docker-compose")
    if not schema:
        pass
    elif tool:
        r = subprocess.run([tool, "-f", os.path.join(deploy_dir, "compose.yaml"), "config", "-q"],
                           capture_output=True, text=True)
        c.check(r.returncode == 0, "docker-compose config -q (Compose schema)",
                (r.stderr or r.stdout).strip())
    else:
        c.check(not require_tools, "docker-compose installed for the schema check",
                "install Debian package docker-compose (scripts/setup.sh)")


# --------------------------------------------------------------- Prometheus
def check_prometheus(c, deploy_dir, require_tools):
    c.section("Prometheus config and rules")
    conf = os.path.join(deploy_dir, "prometheus", "prometheus.yml")
    tool = shutil.which("promtool")
    if not tool:
        c.check(not require_tools, "promtool installed", "Debian package prometheus")
        return
    r = subprocess.run([tool, "check", "config", conf], capture_output=True, text=True)
    c.check(r.returncode == 0, "promtool check config prometheus.yml (and its rule files)",
            (r.stderr + r.stdout).strip())
    tests = os.path.join(deploy_dir, "prometheus", "alerts_test.yml")
    if c.check(os.path.isfile(tests), "alert rules have unit tests (alerts_test.yml)"):
        r = subprocess.run([tool, "test", "rules", tests], capture_output=True, text=True)
        c.check(r.returncode == 0, "promtool test rules alerts_test.yml",
                (r.stderr + r.stdout).strip()[-1500:])


def alert_exprs(parsed):
    out = []
    for rel, docs in parsed.items():
        if rel.startswith("prometheus") and docs and "groups" in docs[0]:
            for g in docs[0]["groups"]:
                for rule in g.get("rules", []):
                    out.append((rule.get("alert") or rule.get("record"), rule["expr"]))
    return out


# ------------------------------------------------------------------ Grafana
def dashboard_targets(dash):
    """(panel title, expr) for every target of every panel, rows flattened."""
    out = []
    def walk(panels):
        for p in panels:
            if p.get("type") == "row":
                walk(p.get("panels", []))
                continue
            for t in p.get("targets", []):
                out.append((p.get("title", ""), t.get("expr", "")))
    walk(dash.get("panels", []))
    return out


def check_dashboard(c, parsed):
    c.section("Grafana dashboard")
    dashes = {k: v[0] for k, v in parsed.items() if k.startswith(os.path.join("grafana", "dashboards"))}
    if not c.check(bool(dashes), "a dashboard JSON in grafana/dashboards/"):
        return []
    exprs = []
    for rel, dash in dashes.items():
        c.check(bool(dash.get("uid")) and bool(dash.get("title")), f"{rel}: uid and title")
        panels = dash.get("panels", [])
        ids = [p.get("id") for p in panels]
        c.check(len(ids) == len(set(ids)) and None not in ids, f"{rel}: panel ids unique")
        c.check(all("gridPos" in p for p in panels), f"{rel}: every panel has a gridPos")
        data_panels = [p for p in panels if p.get("type") != "row"]
        empty = [p.get("title") for p in data_panels
                 if not p.get("targets") or not all(t.get("expr") for t in p["targets"])]
        c.check(not empty, f"{rel}: every panel has PromQL targets", str(empty))
        var_names = {v.get("name") for v in dash.get("templating", {}).get("list", [])}
        ds_uids = {str(p.get("datasource", {}).get("uid")) for p in data_panels}
        c.check(all(u.startswith("${") and u[2:-1] in var_names or u == "tof-prometheus" for u in ds_uids),
                f"{rel}: panels use the data source variable or the provisioned uid", str(ds_uids))
        targets = dashboard_targets(dash)
        exprs += targets
        unknown = {n for _, e in targets for n in metric_names(e) if series_family(n) is None}
        c.check(not unknown, f"{rel}: every metric named is one the server exports", str(unknown))
        # Paren balance is a cheap syntax guard; the live check runs them for real.
        bad = [t for t, e in targets if e.count("(") != e.count(")") or e.count("{") != e.count("}")]
        c.check(not bad, f"{rel}: brackets balance in every expression", str(bad))
        all_expr = "\n".join(e for _, e in targets)
        want = {
            "frames/s": r"rate\(tof_frames_total",
            "macro-pixels/s": r"rate\(tof_macropixels_total",
            "stage latency p50": r"histogram_quantile\(0\.5, .*tof_stage_duration_seconds_bucket",
            "stage latency p95": r"histogram_quantile\(0\.95, .*tof_stage_duration_seconds_bucket",
            "stage latency p99": r"histogram_quantile\(0\.99, .*tof_stage_duration_seconds_bucket",
            "active streams": r"tof_active_streams",
            "in-flight frames": r"tof_frames_in_flight",
            "errors by status": r'tof_frames_total\{status!?=~?"[^"]*"|by \(status\) \(rate\(tof_frames_total',
            "RPC errors by code": r"by \(method, code\) \(rate\(tof_rpc_errors_total",
        }
        for name, pattern in want.items():
            c.check(re.search(pattern, all_expr) is not None, f"{rel}: has a {name} panel")
        stages = set(re.findall(r'stage="([a-z]+)"', all_expr))
        c.check(STAGES <= stages or "by (le, stage)" in all_expr,
                f"{rel}: latency covers every stage", str(stages))
    return exprs


# --------------------------------------------------------------- Kubernetes
def check_k8s(c, deploy_dir, parsed, docker):
    c.section("Kubernetes manifests")
    k8s = {rel: docs for rel, docs in parsed.items() if rel.startswith("k8s" + os.sep)}
    objs = {}
    for rel, docs in k8s.items():
        for d in docs:
            if isinstance(d, dict) and "kind" in d and d.get("kind") != "Kustomization":
                objs.setdefault(d["kind"], []).append((rel, d))
    kinds = {"Deployment", "Service", "HorizontalPodAutoscaler", "PersistentVolumeClaim",
             "NetworkPolicy", "Secret"}
    c.check(kinds <= set(objs), "Deployment, Service, HPA, PVC, NetworkPolicy, Secret shapes present",
            str(sorted(kinds - set(objs))))
    for kind, items in objs.items():
        for rel, d in items:
            c.check(bool(d.get("apiVersion")) and bool(d.get("metadata", {}).get("name")),
                    f"{rel}: {kind} has apiVersion and metadata.name")

    kust = k8s.get(os.path.join("k8s", "kustomization.yaml"))
    ns = None
    if c.check(bool(kust), "k8s/kustomization.yaml present"):
        kz = kust[0]
        ns = kz.get("namespace")
        res = kz.get("resources", [])
        missing = [r for r in res if not os.path.isfile(os.path.join(deploy_dir, "k8s", r))]
        c.check(not missing, "kustomization resources exist", str(missing))
        listed = {os.path.join("k8s", r) for r in res}
        unlisted = [rel for rel in k8s if os.path.dirname(rel) == "k8s"
                    and rel not in listed and not rel.endswith(("kustomization.yaml", ".example.yaml"))]
        c.check(not unlisted, "every manifest is listed in the kustomization", str(unlisted))
        c.check(all(i.get("name") == "tof-server" for i in kz.get("images", [])),
                "kustomization images: rewrites the tof-server image")
    for kind, items in objs.items():
        for rel, d in items:
            if kind != "Namespace" and os.path.dirname(rel) == "k8s":
                c.check(d["metadata"].get("namespace") == ns,
                        f"{rel}: {kind} in namespace {ns}", str(d["metadata"].get("namespace")))

    deps = objs.get("Deployment", [])
    if not c.check(len(deps) == 1, "exactly one Deployment"):
        return
    dep = deps[0][1]
    spec = dep["spec"]
    tmpl = spec["template"]
    pod_labels = tmpl["metadata"].get("labels", {})
    pod = tmpl["spec"]
    c.check(labels_match(spec["selector"].get("matchLabels", {}), pod_labels),
            "Deployment selector matches its pod labels")
    ctrs = pod.get("containers", [])
    ctr = next((x for x in ctrs if x.get("name") == "tof-server"), None)
    if not c.check(ctr is not None, "container tof-server"):
        return
    c.check(ctr.get("image", "").split(":")[0].endswith("tof-server"), "container image is tof-server")
    ports = {p["name"]: p["containerPort"] for p in ctr.get("ports", [])}
    c.check({"grpc", "metrics"} <= set(ports), "container ports named grpc and metrics", str(ports))
    args = ctr.get("args", [])
    listen = arg_value(args, "--listen") or ""
    c.check(listen.startswith("0.0.0.0:") and port_of(listen) == ports.get("grpc"),
            "--listen binds all interfaces on the grpc port", listen)
    ml = arg_value(args, "--metrics-listen") or ""
    c.check(ml and port_of(ml) == ports.get("metrics"), "--metrics-listen on the metrics port", ml)

    res = ctr.get("resources", {})
    req, lim = res.get("requests", {}), res.get("limits", {})
    c.check({"cpu", "memory"} <= set(req) and {"cpu", "memory"} <= set(lim),
            "resource requests and limits for cpu and memory", str(res))
    try:
        c.check(cpu_cores(req["cpu"]) <= cpu_cores(lim["cpu"])
                and memory_bytes(req["memory"]) <= memory_bytes(lim["memory"]),
                "requests do not exceed limits")
        workers = arg_value(args, "--workers")
        c.check(workers is None or int(workers) <= max(1, int(cpu_cores(lim["cpu"]))),
                "--workers no more than the CPU limit", f"{workers} vs {lim['cpu']}")
    except (KeyError, ValueError) as e:
        c.check(False, "resource quantities parse", str(e))

    for probe in ("livenessProbe", "readinessProbe"):
        p = ctr.get(probe, {})
        g = p.get("grpc")
        c.check(isinstance(g, dict) and isinstance(g.get("port"), int) and g["port"] == ports.get("grpc"),
                f"{probe} is a native gRPC probe on the grpc port (integer)", str(p))
    sp = ctr.get("startupProbe")
    if sp:
        c.check(sp.get("grpc", {}).get("port") == ports.get("grpc"), "startupProbe gRPC on the grpc port")

    psc = pod.get("securityContext", {})
    csc = ctr.get("securityContext", {})
    c.check(psc.get("runAsNonRoot") is True and psc.get("runAsUser") == IMAGE_UID,
            f"pod runs as non-root uid {IMAGE_UID} (the image's user)", str(psc))
    c.check(psc.get("fsGroup") == IMAGE_UID, "fsGroup makes the calibration volume writable")
    c.check(csc.get("allowPrivilegeEscalation") is False and "ALL" in csc.get("capabilities", {}).get("drop", []),
            "container drops capabilities and privilege escalation")

    grace = float(arg_value(args, "--grace-period-s") or 0)
    pre = ctr.get("lifecycle", {}).get("preStop", {}).get("exec", {}).get("command", [])
    pre_s = float(pre[-1]) if pre and pre[0] == "sleep" else 0
    c.check(pod.get("terminationGracePeriodSeconds", 30) > grace + pre_s,
            "terminationGracePeriodSeconds > preStop + --grace-period-s",
            f"{pod.get('terminationGracePeriodSeconds')} vs {pre_s}+{grace}")

    vols = {v["name"]: v for v in pod.get("volumes", [])}
    mounts = {m["name"]: m for m in ctr.get("volumeMounts", [])}
    c.check(set(mounts) <= set(vols), "every volumeMount has a volume", str(set(mounts) - set(vols)))
    cal = arg_value(args, "--calibration-dir")
    pvc_names = {d["metadata"]["name"] for _, d in objs.get("PersistentVolumeClaim", [])}
    cal_mount = [m for m in mounts.values() if m["mountPath"] == cal]
    c.check(bool(cal_mount) and "persistentVolumeClaim" in vols.get(cal_mount[0]["name"], {})
            and vols[cal_mount[0]["name"]]["persistentVolumeClaim"]["claimName"] in pvc_names,
            "--calibration-dir is a mounted PersistentVolumeClaim that exists", str(cal))
    for _, pvc in objs.get("PersistentVolumeClaim", []):
        modes = pvc["spec"].get("accessModes", [])
        c.check("ReadWriteMany" in modes or spec.get("replicas", 1) == 1,
                "PVC is ReadWriteMany (shared by replicas)", str(modes))
        c.check("storage" in pvc["spec"].get("resources", {}).get("requests", {}), "PVC requests storage")

    secrets = {d["metadata"]["name"]: d for _, d in objs.get("Secret", [])}
    def secret_keys(s):
        return set(s.get("data", {})) | set(s.get("stringData", {}))
    for v in vols.values():
        if "secret" in v:
            name = v["secret"]["secretName"]
            c.check(name in secrets, f"secret volume {v['name']} -> Secret {name} documented")
            keys = {i["key"] for i in v["secret"].get("items", [])}
            c.check(name in secrets and keys <= secret_keys(secrets[name]),
                    f"Secret {name} has the keys the volume maps", str(keys))
    for e in ctr.get("env", []):
        ref = e.get("valueFrom", {}).get("secretKeyRef")
        if ref:
            c.check(ref["name"] in secrets and ref["key"] in secret_keys(secrets[ref["name"]]),
                    f"env {e['name']} -> Secret {ref['name']}/{ref['key']}")
    token = arg_value(args, "--token-file")
    token_from_env = any(e.get("name") == "TOF_SERVER_TOKEN" and "secretKeyRef" in e.get("valueFrom", {})
                         for e in ctr.get("env", []))
    token_mounted = token and any(token.startswith(m["mountPath"].rstrip("/") + "/")
                                  and "secret" in vols.get(m["name"], {}) for m in mounts.values())
    c.check(bool(token_mounted) or token_from_env, "the token comes from a Secret", str(token))
    tls_secret = [v for v in vols.values() if "secret" in v and "tls" in v["secret"]["secretName"]]
    c.check(bool(tls_secret), "TLS material is a Secret volume")
    c.check(csc.get("readOnlyRootFilesystem") is not True
            or any(m["mountPath"] == "/tmp" for m in mounts.values()),
            "read-only root file system has a writable /tmp")

    svcs = [d for _, d in objs.get("Service", [])]
    headless = [s for s in svcs if s["spec"].get("clusterIP") == "None"]
    if c.check(bool(headless), "a headless Service (clusterIP: None)"):
        s = headless[0]
        c.check(labels_match(s["spec"].get("selector", {}), pod_labels), "Service selects the server pods")
        sp = {p["name"]: p for p in s["spec"].get("ports", [])}
        g = sp.get("grpc", {})
        c.check(g.get("targetPort") in ("grpc", ports.get("grpc")) and g.get("port") == ports.get("grpc"),
                "Service grpc port targets the container's grpc port", str(g))
        c.check(s["spec"].get("publishNotReadyAddresses") is not True,
                "Service publishes only ready pods to DNS")

    hpas = [d for _, d in objs.get("HorizontalPodAutoscaler", [])]
    if c.check(len(hpas) == 1, "one HorizontalPodAutoscaler"):
        h = hpas[0]
        ref = h["spec"]["scaleTargetRef"]
        c.check(h["apiVersion"] == "autoscaling/v2", "HPA uses autoscaling/v2")
        c.check(ref.get("kind") == "Deployment" and ref.get("name") == dep["metadata"]["name"],
                "HPA targets the Deployment", str(ref))
        lo, hi = h["spec"].get("minReplicas", 1), h["spec"]["maxReplicas"]
        c.check(1 <= lo <= hi, "1 <= minReplicas <= maxReplicas", f"{lo}..{hi}")
        cpu_metric = [m for m in h["spec"].get("metrics", [])
                      if m.get("type") == "Resource" and m["resource"]["name"] == "cpu"]
        c.check(not cpu_metric or "cpu" in req, "CPU-utilisation HPA has a CPU request to measure against")
        c.check(bool(h["spec"].get("metrics")), "HPA has at least one metric")

    for rel, np_ in objs.get("NetworkPolicy", []):
        c.check(labels_match(np_["spec"]["podSelector"].get("matchLabels", {}), pod_labels),
                "NetworkPolicy selects the server pods")
        c.check("Ingress" in np_["spec"].get("policyTypes", []), "NetworkPolicy restricts ingress")
        allowed = {p.get("port") for rule in np_["spec"].get("ingress", []) for p in rule.get("ports", [])}
        c.check({ports.get("grpc"), ports.get("metrics")} <= allowed,
                "NetworkPolicy admits the grpc and metrics ports", str(allowed))
        if "Egress" in np_["spec"].get("policyTypes", []):
            eg = {p.get("port") for rule in np_["spec"].get("egress", []) for p in rule.get("ports", [])}
            c.check(53 in eg, "NetworkPolicy egress still allows DNS")

    for rel, pdb in objs.get("PodDisruptionBudget", []):
        c.check(labels_match(pdb["spec"]["selector"].get("matchLabels", {}), pod_labels),
                "PodDisruptionBudget selects the server pods")

    image_cmd = docker.get("cmd", [])
    if image_cmd:
        c.check(arg_value(image_cmd, "--calibration-dir") == cal,
                "Deployment and image agree on the calibration dir", f"{cal}")

    # Overlays: each kustomization's resources and patches must exist, and
    # JSON 6902 patches of the Deployment must apply and give a consistent pod.
    for rel, docs in k8s.items():
        if rel.endswith("kustomization.yaml") and os.path.dirname(rel) != "k8s":
            base = os.path.join(deploy_dir, os.path.dirname(rel))
            kz = docs[0]
            refs = list(kz.get("resources", [])) + [p["path"] for p in kz.get("patches", []) if "path" in p]
            missing = [r for r in refs if not os.path.exists(os.path.join(base, r))]
            if not c.check(not missing, f"{rel}: resources and patches exist", str(missing)):
                continue
            for p in kz.get("patches", []):
                if p.get("target", {}).get("kind") != "Deployment":
                    continue
                ops = load_yaml_docs(os.path.join(base, p["path"]))[0]
                try:
                    patched = apply_json_patch(dep, ops)
                except (KeyError, IndexError, ValueError, TypeError) as e:
                    c.check(False, f"{rel}: Deployment patch applies", repr(e))
                    continue
                c.check(True, f"{rel}: Deployment patch applies")
                check_patched_pod(c, rel, patched, secrets, ports)


def apply_json_patch(doc, ops):
    """RFC 6902 add / replace / remove on a deep copy (enough for overlays)."""
    import copy
    doc = copy.deepcopy(doc)
    for op in ops:
        parts = [x.replace("~1", "/").replace("~0", "~") for x in op["path"].split("/")[1:]]
        parent = doc
        for key in parts[:-1]:
            parent = parent[int(key)] if isinstance(parent, list) else parent[key]
        last = parts[-1]
        if op["op"] == "add":
            if isinstance(parent, list):
                parent.insert(len(parent) if last == "-" else int(last), op["value"])
            else:
                parent[last] = op["value"]
        elif op["op"] == "replace":
            if isinstance(parent, list):
                parent[int(last)] = op["value"]
            else:
                if last not in parent:
                    raise KeyError(f"replace of missing {op['path']}")
                parent[last] = op["value"]
        elif op["op"] == "remove":
            del parent[int(last) if isinstance(parent, list) else last]
        else:
            raise ValueError(f"unsupported op {op['op']}")
    return doc


def check_patched_pod(c, rel, dep, secrets, ports):
    pod = dep["spec"]["template"]["spec"]
    ctr = pod["containers"][0]
    vols = {v["name"]: v for v in pod.get("volumes", [])}
    mounts = list(ctr.get("volumeMounts", []))
    c.check(all(m["name"] in vols for m in mounts), f"{rel}: every mount has a volume")
    def secret_file(path):
        for m in mounts:
            if path.startswith(m["mountPath"].rstrip("/") + "/"):
                v = vols.get(m["name"], {})
                return "secret" in v and v["secret"]["secretName"] in secrets and \
                    v["secret"].get("optional") is not True
        return False
    args = ctr.get("args", [])
    tls = {f: arg_value(args, f) for f in ("--tls-cert", "--tls-key", "--tls-client-ca")}
    c.check(all(tls.values()) and all(secret_file(v) for v in tls.values()),
            f"{rel}: TLS flags name files in required Secret volumes", str(tls))
    for probe in ("startupProbe", "readinessProbe", "livenessProbe"):
        cmd = ctr.get(probe, {}).get("exec", {}).get("command", [])
        files = [arg_value(cmd, f) for f in ("--tls-ca", "--tls-cert", "--tls-key")]
        target = arg_value(cmd, "--target") or ":0"
        c.check(cmd[:2] == ["tof-client", "health"] and port_of(target) == ports.get("grpc")
                and all(f and secret_file(f) for f in files),
                f"{rel}: {probe} runs tof-client health over TLS on the grpc port", str(cmd))


# -------------------------------------------------------- cross references
def check_server_defines(c, server_src, exprs):
    c.section("metrics the files use exist in the server")
    defined = set()
    for root, _, files in os.walk(server_src):
        for name in files:
            if name.endswith((".cc", ".h", ".cpp")):
                with open(os.path.join(root, name), encoding="utf-8", errors="replace") as f:
                    defined |= set(re.findall(r'"(tof_[a-z0-9_]+)"', f.read()))
    c.check(bool(defined), f"server sources under {server_src} define tof_* metrics")
    used = {series_family(n) or n for _, e in exprs for n in metric_names(e)}
    missing = sorted(used - defined)
    c.check(not missing, "every metric the dashboard and alerts use is defined by the server",
            ", ".join(missing))


def grafana_to_promql(expr):
    return (expr.replace("$__rate_interval", "1m").replace("$__interval", "15s")
            .replace('=~"$job"', '=~".+"').replace('=~"$instance"', '=~".+"'))


def check_live(c, url, exprs, expect_data):
    c.section(f"expressions run against {url}")
    for title, expr in exprs:
        q = grafana_to_promql(expr)
        try:
            with urllib.request.urlopen(f"{url}/api/v1/query?" + urllib.parse.urlencode({"query": q}),
                                        timeout=10) as r:
                body = json.load(r)
        except urllib.error.HTTPError as e:
            body = json.load(e)
        except (urllib.error.URLError, OSError) as e:
            c.check(False, f"{title}: query reached Prometheus", str(e))
            continue
        ok = body.get("status") == "success"
        c.check(ok, f"{title}: accepted by Prometheus", body.get("error", ""))
        if ok and expect_data and re.search(r"tof_(frames|macropixels)_total|tof_stage_duration|tof_build_info", q) \
                and "status!=" not in q and 'status="error"' not in q:
            result = body["data"]["result"]
            c.check(bool(result), f"{title}: returns samples ({q[:60]}...)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--deploy-dir", default=os.path.dirname(os.path.abspath(__file__)))
    ap.add_argument("--require-tools", action="store_true",
                    help="fail when docker-compose or promtool is missing")
    ap.add_argument("--server-src", help="server sources: the metrics used must be defined there")
    ap.add_argument("--prometheus", help="base URL of a live Prometheus to run every expression on")
    ap.add_argument("--expect-data", action="store_true",
                    help="with --prometheus: throughput and latency queries must return samples")
    ap.add_argument("--skip-compose-schema", action="store_true",
                    help="leave out `docker-compose config` (the mutation test's speed-up)")
    ap.add_argument("--live-only", action="store_true", help="only the --prometheus checks")
    a = ap.parse_args()
    d = os.path.abspath(a.deploy_dir)
    c = Checker()
    parsed = check_parse(c, d)
    if not a.live_only:
        docker = check_dockerfile(c, d)
        check_compose(c, d, parsed, a.require_tools, schema=not a.skip_compose_schema)
        check_prometheus(c, d, a.require_tools)
        check_k8s(c, d, parsed, docker)
    panel_exprs = check_dashboard(c, parsed)
    rule_exprs = alert_exprs(parsed)
    if a.server_src:
        check_server_defines(c, a.server_src, panel_exprs + rule_exprs)
    if a.prometheus:
        url = a.prometheus.rstrip("/")
        check_live(c, url, panel_exprs, a.expect_data)
        # Alert expressions end in a threshold: empty results are normal.
        check_live(c, url, rule_exprs, expect_data=False)
    total = c.passed + len(c.failed)
    if c.failed:
        print(f"validate: {len(c.failed)} of {total} checks FAILED")
    else:
        print(f"validate: all {total} checks ok")
    for f in c.failed:
        print(f"  failed: {f}")
    return 1 if c.failed else 0


if __name__ == "__main__":
    sys.exit(main())
