#!/usr/bin/env python3
"""Validates the deployment files in deploy/ without a cluster or a daemon.

What it checks (each check prints one line; the exit code is 1 if any fails):
  * every YAML and JSON file under deploy/ parses;
  * Dockerfile: ARG BASE, multi-stage, no -dev packages in the runtime stage,
    libpq-dev in the build stage and libpq5 in the runtime stage, non-root
    USER, EXPOSE of the gRPC and metrics ports, the calibration VOLUME that
    the default `--calibration-store dir:` uses, a HEALTHCHECK through
    `tof-client health`, ENTRYPOINT tof-server;
  * postgres/Dockerfile: ARG BASE, Debian's postgresql package, non-root
    numeric uid, EXPOSE 5432, the data VOLUME, a pg_isready HEALTHCHECK, an
    entrypoint copied from a file that exists (and passes `bash -n`);
  * compose.yaml: postgres, two or more tof-server replicas, prometheus and
    grafana; per replica the ports, health check, a PostgreSQL store whose DSN
    names the postgres service, port, database and user, the password through
    PGPASSWORD interpolated from the environment / deploy/.env (the same
    variable the database's POSTGRES_PASSWORD uses), and a wait for postgres
    to be healthy; distinct host ports; the Prometheus scrape targets naming
    every replica and its metrics port; volumes that point at files that
    exist; Grafana's provisioning; deploy/.gitignore keeping .env out of git;
    `docker-compose config -q` (schema, with placeholders for the required
    variables) when docker-compose is installed;
  * no password on any command line: Dockerfile CMD/ENTRYPOINT/HEALTHCHECK,
    compose commands and health checks, Kubernetes args, commands, probes and
    hooks (the overlays' patched pods included);
  * prometheus.yml and alerts.yml: `promtool check config` (also checks rules)
    and `promtool test rules alerts_test.yml` (the alerts fire when they should);
  * Grafana: the data source URL, the dashboard provider path matching the
    compose mount, and the dashboard (unique panel ids, every panel has a
    PromQL target, required panels present, every metric it names exists);
  * Kubernetes manifests: the Deployment (resources, native gRPC probes on the
    gRPC container port, args agreeing with the ports, non-root matching the
    image's uid, the calibration store from a Secret, no PersistentVolumeClaim,
    Secret references that resolve to documented names and keys), the headless
    Service, the HPA target, the NetworkPolicy ports and its egress to the
    database; the example PostgreSQL StatefulSet (headless Service and ports
    agreeing with the documented DSN, pg_isready probes, non-root uid of the
    image, password from a Secret, data from a volumeClaimTemplate, fast
    shutdown) and its NetworkPolicy (ingress only from tof-server); every
    kustomization's files listed, namespaces, image rewrites.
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
HISTOGRAMS = {"tof_stage_duration_seconds", "tof_queue_wait_seconds",
              "tof_calibration_store_write_seconds",
              "tof_calibration_store_notify_lag_seconds"}
COUNTERS = {"tof_frames_total", "tof_macropixels_total", "tof_rpc_errors_total"}
GAUGES = {"tof_active_streams", "tof_frames_in_flight", "tof_calibrations",
          "tof_build_info", "tof_calibration_store_up"}
FAMILIES = HISTOGRAMS | COUNTERS | GAUGES
STAGES = {"decode", "refine", "estimate", "total"}
IMAGE_UID = 10001
POSTGRES_UID = 999              # deploy/postgres/Dockerfile, as upstream postgres:15
POSTGRES_DEFAULT_PORT = 5432
CALIBRATION_VOLUME = "/var/lib/tof/calibrations"
PASSWORD_VARIABLES = ("PGPASSWORD", "POSTGRES_PASSWORD")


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




# ------------------------------------------------------ connection strings
def parse_dsn(spec):
    """libpq connection string -> {keyword: value}, or None if it is none.

    Both forms: a URI postgresql://[user[:password]@][host[:port][,...]][/dbname][?k=v&...]
    and key = value pairs (values optionally single-quoted)."""
    spec = spec.strip()
    for scheme in ("postgresql://", "postgres://"):
        if spec.startswith(scheme):
            rest = spec[len(scheme):]
            rest, _, query = rest.partition("?")
            netloc, slash, path = rest.partition("/")
            out = {}
            if "@" in netloc:
                userinfo, _, netloc = netloc.rpartition("@")
                user, colon, password = userinfo.partition(":")
                if user:
                    out["user"] = urllib.parse.unquote(user)
                if colon:
                    out["password"] = urllib.parse.unquote(password)
            hosts, ports = [], []
            for hp in filter(None, netloc.split(",")):
                if hp.startswith("["):
                    h, _, p = hp[1:].partition("]")
                    p = p.lstrip(":")
                else:
                    h, _, p = hp.partition(":")
                hosts.append(urllib.parse.unquote(h))
                ports.append(p)
            if hosts:
                out["host"] = ",".join(hosts)
            if any(ports):
                out["port"] = ",".join(ports)
            if slash and path:
                out["dbname"] = urllib.parse.unquote(path)
            for k, v in urllib.parse.parse_qsl(query, keep_blank_values=True):
                out[k] = v
            return out
    if "=" not in spec:
        return None
    out, pos = {}, 0
    pair = re.compile(r"\s*([A-Za-z_]+)\s*=\s*('(?:[^'\\]|\\.)*'|[^\s']*)\s*")
    while pos < len(spec):
        m = pair.match(spec, pos)
        if not m or m.end() == pos:
            return None
        v = m.group(2)
        if v.startswith("'"):
            v = re.sub(r"\\(.)", r"\1", v[1:-1])
        out[m.group(1)] = v
        pos = m.end()
    return out or None


def store_kind(spec):
    """'dir', 'postgresql' or None for a --calibration-store value."""
    if spec is None:
        return None
    if spec.startswith("dir:") and len(spec) > 4:
        return "dir"
    return "postgresql" if parse_dsn(spec) else None


def dsn_port(dsn):
    """The (first) port a parsed DSN names; libpq's default when none."""
    p = str(dsn.get("port") or POSTGRES_DEFAULT_PORT).split(",")[0]
    return int(p) if p.isdigit() else None


def password_findings(words):
    """Why a command line (list of words) carries a password; empty if not."""
    found = []
    for w in words:
        w = str(w)
        if re.search(r"\bpassword\s*=", w, re.I):
            found.append(f"password= in {w[:60]!r}")
        if re.search(r"\b(PGPASSWORD|POSTGRES_PASSWORD)=", w):
            found.append(f"password variable set in {w[:60]!r}")
        if re.search(r"--password\b|--pgpassword\b", w):
            found.append(f"password flag {w[:60]!r}")
        for m in re.finditer(r"postgres(?:ql)?://\S+", w):
            d = parse_dsn(m.group(0)) or {}
            if d.get("password"):
                found.append(f"password in URI {m.group(0)[:60]!r}")
    return found


def is_interpolated(value):
    """A Compose value that is a whole ${VAR...} interpolation (not a literal)."""
    return isinstance(value, str) and re.fullmatch(r"\$\{[A-Za-z_][A-Za-z0-9_]*(?:[:?-][^}]*)?\}", value) is not None


def interpolated_name(value):
    """The variable of a ${VAR...} interpolation, else None."""
    m = re.match(r"\$\{([A-Za-z_][A-Za-z0-9_]*)", str(value))
    return m.group(1) if m else None


def env_map(env):
    """Compose `environment:` (mapping or list of K=V) -> dict."""
    if isinstance(env, dict):
        return {k: ("" if v is None else str(v)) for k, v in env.items()}
    out = {}
    for item in env or []:
        k, _, v = str(item).partition("=")
        out[k] = v
    return out


def stage_installs(stage):
    return " ".join(v for k, v in stage if k == "RUN" and "apt-get install" in v)


def exec_form(text):
    """Words of a JSON exec-form instruction, or the shell form split on spaces."""
    try:
        words = json.loads(text)
        return [str(w) for w in words] if isinstance(words, list) else [str(words)]
    except (json.JSONDecodeError, ValueError):
        return text.split()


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
    dev = re.findall(r"\b[\w.+-]+-dev\b", stage_installs(runtime))
    c.check(not dev, "runtime stage installs no -dev packages", " ".join(dev))
    c.check("libgrpc++-dev" in stage_installs(build) and "cmake" in stage_installs(build),
            "build stage installs the compilers and -dev packages")
    c.check(re.search(r"\blibpq-dev\b", stage_installs(build)) is not None,
            "build stage installs libpq-dev (the PostgreSQL calibration store)")
    c.check(re.search(r"\blibpq5\b", stage_installs(runtime)) is not None,
            "runtime stage installs libpq5")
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
    c.check(CALIBRATION_VOLUME in volumes, f"VOLUME {CALIBRATION_VOLUME}")
    hc = [v for k, v in runtime if k == "HEALTHCHECK"]
    c.check(bool(hc) and "tof-client health" in hc[-1], "HEALTHCHECK runs tof-client health")
    ep = [v for k, v in runtime if k == "ENTRYPOINT"]
    c.check(bool(ep) and json.loads(ep[-1])[0] == "tof-server", "ENTRYPOINT is tof-server")
    cmd = [v for k, v in runtime if k == "CMD"]
    cmd_args = json.loads(cmd[-1]) if cmd else []
    c.check(arg_value(cmd_args, "--listen") == "0.0.0.0:50051"
            and arg_value(cmd_args, "--metrics-listen") == "0.0.0.0:9464",
            "default CMD listens on 0.0.0.0:50051 and 0.0.0.0:9464", str(cmd_args))
    c.check(arg_value(cmd_args, "--calibration-store") == "dir:" + CALIBRATION_VOLUME
            and arg_value(cmd_args, "--calibration-dir") is None,
            f"default CMD keeps calibrations in the volume (--calibration-store dir:{CALIBRATION_VOLUME})",
            str(cmd_args))
    ignore = os.path.join(deploy_dir, "..", ".dockerignore")
    if c.check(os.path.isfile(ignore), ".dockerignore at the build context root"):
        with open(ignore, encoding="utf-8") as f:
            entries = {ln.strip() for ln in f if ln.strip() and not ln.startswith("#")}
        c.check({"build", "build-*", ".git"} <= entries,
                ".dockerignore excludes .git and build directories", str(entries))
    command_lines = [("Dockerfile CMD", cmd_args)] + \
        [("Dockerfile " + k, exec_form(v)) for k, v in runtime if k in ("ENTRYPOINT", "HEALTHCHECK")]
    return {"cmd": cmd_args, "command_lines": command_lines}


def check_postgres_dockerfile(c, deploy_dir):
    """The database image of compose.yaml and k8s/postgres/."""
    c.section("postgres/Dockerfile")
    path = os.path.join(deploy_dir, "postgres", "Dockerfile")
    if not c.check(os.path.isfile(path), "deploy/postgres/Dockerfile exists"):
        return {}
    ins = parse_dockerfile(path)
    froms = [i for i, (k, _) in enumerate(ins) if k == "FROM"]
    c.check(bool(froms) and any(k == "ARG" and v.startswith("BASE") for k, v in ins[: froms[0]]),
            "postgres image: ARG BASE declared before FROM")
    c.check(bool(froms) and all("${BASE}" in ins[i][1] or "$BASE" in ins[i][1] for i in froms),
            "postgres image: FROM ${BASE} (the Debian 12 base of deploy/Dockerfile)")
    final = ins[froms[-1]:] if froms else []
    args = {v.split("=", 1)[0]: v.split("=", 1)[1] for k, v in ins if k == "ARG" and "=" in v}
    installs = stage_installs(final).replace("${PG_MAJOR}", args.get("PG_MAJOR", "15"))
    packages = {w.strip("\"'") for seg in re.findall(r"apt-get install([^&;|]*)", installs)
                for w in seg.split() if not w.startswith("-")}
    c.check(bool(packages & {"postgresql", "postgresql-15"}),
            "postgres image installs Debian's postgresql (15) package", str(sorted(packages)))
    users = [v for k, v in final if k == "USER"]
    uid = users[-1].split(":")[0] if users else ""
    c.check(uid.isdigit() and int(uid) != 0,
            "postgres image runs as a non-root numeric USER", str(users))
    c.check(uid == str(POSTGRES_UID), f"postgres image USER is uid {POSTGRES_UID} (as upstream postgres:15)",
            str(users))
    exposed = {p.split("/")[0] for k, v in final if k == "EXPOSE" for p in v.split()}
    c.check(str(POSTGRES_DEFAULT_PORT) in exposed, "postgres image EXPOSE 5432", str(exposed))
    env = " ".join(v for k, v in final if k == "ENV")
    pgdata = re.search(r"\bPGDATA=(\S+)", env)
    volumes = " ".join(v for k, v in final if k == "VOLUME")
    c.check(pgdata is not None and pgdata.group(1) in volumes,
            "postgres image: PGDATA is its VOLUME", f"{pgdata and pgdata.group(1)} vs {volumes}")
    hc = [v for k, v in final if k == "HEALTHCHECK"]
    c.check(bool(hc) and "pg_isready" in hc[-1], "postgres image HEALTHCHECK runs pg_isready")
    stop = [v for k, v in final if k == "STOPSIGNAL"]
    c.check(bool(stop) and stop[-1] in ("SIGINT", "2"),
            "postgres image stops with SIGINT (fast shutdown)", str(stop))
    ep = [v for k, v in final if k == "ENTRYPOINT"]
    ep_words = exec_form(ep[-1]) if ep else []
    sources = {}
    for k, v in final:
        if k == "COPY" and "--from=" not in v:
            words = [w for w in v.split() if not w.startswith("--")]
            if len(words) >= 2:
                sources[words[-1]] = words[:-1]
    target = next((t for t in sources if ep_words and os.path.basename(t) == os.path.basename(ep_words[0])), None)
    src = os.path.normpath(os.path.join(deploy_dir, "..", sources[target][0])) if target else None
    if c.check(src is not None and os.path.isfile(src),
               "postgres image's ENTRYPOINT is a script COPYed from a file that exists",
               f"{ep_words} from {src}"):
        if shutil.which("bash"):
            r = subprocess.run(["bash", "-n", src], capture_output=True, text=True)
            c.check(r.returncode == 0, f"{os.path.relpath(src, os.path.join(deploy_dir, '..'))} passes bash -n",
                    r.stderr.strip())
    return {"uid": int(uid) if uid.isdigit() else None, "pgdata": pgdata and pgdata.group(1),
            "command_lines": [("postgres/Dockerfile " + k, exec_form(v))
                              for k, v in final if k in ("CMD", "ENTRYPOINT", "HEALTHCHECK")]}


# ------------------------------------------------------------------ compose
def compose_dockerfile(deploy_dir, svc):
    """Normalised path of the Dockerfile a Compose service builds, or None."""
    build = svc.get("build")
    if not build:
        return None
    if isinstance(build, str):
        build = {"context": build}
    ctx = os.path.normpath(os.path.join(deploy_dir, build.get("context", ".")))
    return os.path.normpath(os.path.join(ctx, build.get("dockerfile", "Dockerfile")))


def compose_command(svc):
    cmd = svc.get("command", [])
    return cmd.split() if isinstance(cmd, str) else [str(x) for x in cmd]


def depends_condition(svc, name):
    dep = svc.get("depends_on", {})
    if isinstance(dep, list):
        return "service_started" if name in dep else None
    return (dep.get(name) or {}).get("condition", "service_started") if name in dep else None


def check_compose(c, deploy_dir, parsed, require_tools, schema=True):
    c.section("compose.yaml")
    docs = parsed.get("compose.yaml")
    if not c.check(bool(docs), "compose.yaml present and parsed"):
        return []
    comp = docs[0]
    services = comp.get("services", {})
    server_dockerfile = os.path.normpath(os.path.join(deploy_dir, "Dockerfile"))
    pg_dockerfile = os.path.normpath(os.path.join(deploy_dir, "postgres", "Dockerfile"))
    servers = {n: s for n, s in services.items()
               if compose_dockerfile(deploy_dir, s) == server_dockerfile
               or str(s.get("image", "")).split(":")[0].endswith("tof-server")}
    c.check({"postgres", "prometheus", "grafana"} <= set(services),
            "services postgres, prometheus, grafana", str(sorted(services)))
    c.check(len(servers) >= 2, "two or more tof-server replicas (services built from deploy/Dockerfile)",
            str(sorted(servers)))
    command_lines = []

    # The database the replicas share.
    pg = services.get("postgres", {})
    pg_env = env_map(pg.get("environment"))
    c.check(compose_dockerfile(deploy_dir, pg) == pg_dockerfile and os.path.isfile(pg_dockerfile)
            or str(pg.get("image", "")).startswith("postgres:"),
            "postgres builds deploy/postgres/Dockerfile (or uses the upstream postgres image)",
            str(compose_dockerfile(deploy_dir, pg)))
    pg_hc = pg.get("healthcheck", {}).get("test", [])
    pg_hc_words = pg_hc if isinstance(pg_hc, list) else str(pg_hc).split()
    c.check("pg_isready" in " ".join(map(str, pg_hc_words)), "postgres healthcheck runs pg_isready",
            str(pg_hc))
    command_lines += [("compose postgres command", compose_command(pg)),
                      ("compose postgres healthcheck", pg_hc_words)]
    pg_port = int(pg_env.get("PGPORT") or POSTGRES_DEFAULT_PORT)
    pw_value = pg_env.get("POSTGRES_PASSWORD")
    c.check(("POSTGRES_PASSWORD_FILE" in pg_env and pw_value is None) or is_interpolated(pw_value),
            "postgres password is interpolated from the environment / .env, not written in compose.yaml",
            str(pw_value))
    pgdata = pg_env.get("PGDATA", "/var/lib/postgresql/data")
    pg_mounts = [str(v).split(":")[1] for v in pg.get("volumes", []) if ":" in str(v)]
    c.check(any(pgdata == m or pgdata.startswith(m.rstrip("/") + "/") for m in pg_mounts),
            "postgres data volume holds PGDATA", f"{pgdata} vs {pg_mounts}")
    pg_user = pg_env.get("POSTGRES_USER", "postgres")
    pg_db = pg_env.get("POSTGRES_DB", pg_user)

    published_hosts = {}
    for name, srv in sorted(servers.items()):
        build = srv.get("build", {})
        c.check(os.path.isfile(compose_dockerfile(deploy_dir, srv) or ""),
                f"{name} build context and dockerfile resolve", str(build))
        cmd = compose_command(srv)
        command_lines.append((f"compose {name} command", cmd))
        grpc_port = port_of(arg_value(cmd, "--listen") or ":0")
        metrics_port = port_of(arg_value(cmd, "--metrics-listen") or ":0")
        c.check(grpc_port > 0 and metrics_port > 0, f"{name} command sets --listen and --metrics-listen")
        c.check((arg_value(cmd, "--listen") or "").startswith("0.0.0.0:"),
                f"{name} listens on all interfaces inside its container")
        ports = [str(p) for p in srv.get("ports", [])]
        published = {p.split(":")[-1] for p in ports}
        c.check({str(grpc_port), str(metrics_port)} <= published,
                f"{name} publishes its gRPC and metrics ports", str(published))
        for p in ports:
            parts = p.split(":")
            if len(parts) >= 2:
                published_hosts.setdefault(":".join(parts[:-1]), []).append(name)
        hc = srv.get("healthcheck", {}).get("test", [])
        hc_words = hc if isinstance(hc, list) else str(hc).split()
        hc_text = " ".join(map(str, hc_words))
        command_lines.append((f"compose {name} healthcheck", hc_words))
        c.check("tof-client health" in hc_text and f":{grpc_port}" in hc_text,
                f"{name} healthcheck runs tof-client health on the gRPC port", hc_text)
        grace = float(arg_value(cmd, "--grace-period-s") or 0)
        sgp = str(srv.get("stop_grace_period", "10s"))
        c.check(float(sgp.rstrip("s")) > grace, f"{name} stop_grace_period exceeds --grace-period-s",
                f"{sgp} vs {grace}")

        env = env_map(srv.get("environment"))
        spec = arg_value(cmd, "--calibration-store") or env.get("TOF_CALIBRATION_STORE")
        from_file = arg_value(cmd, "--calibration-store-file")
        c.check((spec is not None or from_file is not None) and arg_value(cmd, "--calibration-dir") is None,
                f"{name} names its calibration store (--calibration-store, --calibration-store-file "
                "or TOF_CALIBRATION_STORE; no --calibration-dir)", str(cmd))
        if from_file is not None:
            continue                 # a mounted file: its content is not in the repository
        dsn = parse_dsn(spec or "") if store_kind(spec) == "postgresql" else None
        if not c.check(dsn is not None, f"{name} uses the PostgreSQL store shared by the replicas", str(spec)):
            continue
        c.check(dsn.get("host") == "postgres" and dsn_port(dsn) == pg_port,
                f"{name}: the DSN's host and port are the postgres service's", f"{spec} vs postgres:{pg_port}")
        c.check(dsn.get("user") == pg_user and dsn.get("dbname") == pg_db,
                f"{name}: the DSN's user and dbname are postgres' POSTGRES_USER and POSTGRES_DB",
                f"{spec} vs {pg_user}/{pg_db}")
        pgpass = env.get("PGPASSWORD")
        c.check(is_interpolated(pgpass) or "passfile" in dsn or "PGPASSFILE" in env,
                f"{name}: PGPASSWORD is interpolated from the environment / .env, not written in compose.yaml",
                str(pgpass))
        if pgpass is not None and pw_value is not None:
            c.check(interpolated_name(pgpass) is not None
                    and interpolated_name(pgpass) == interpolated_name(pw_value),
                    f"{name}: PGPASSWORD and postgres' POSTGRES_PASSWORD are the same variable",
                    f"{pgpass} vs {pw_value}")
        c.check(depends_condition(srv, "postgres") == "service_healthy",
                f"{name} waits for postgres to be healthy (depends_on condition: service_healthy)",
                str(srv.get("depends_on")))
    clashes = {h: n for h, n in published_hosts.items() if len(n) > 1}
    c.check(not clashes, "tof-server replicas publish distinct host ports", str(clashes))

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
        want = {f"{n}:{port_of(arg_value(compose_command(s), '--metrics-listen') or ':0')}"
                for n, s in servers.items()}
        c.check(bool(want) and want <= set(targets),
                "Prometheus scrapes every tof-server replica at <service>:<metrics port>",
                f"{sorted(want - set(targets))} missing from {targets}")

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

    # The interpolated password lives in deploy/.env, which git must not see.
    with open(os.path.join(deploy_dir, "compose.yaml"), encoding="utf-8") as f:
        compose_text = f.read()
    required = sorted(set(re.findall(r"\$\{([A-Za-z_][A-Za-z0-9_]*):?\?", compose_text)))
    gitignore = os.path.join(deploy_dir, ".gitignore")
    ignored = set()
    if os.path.isfile(gitignore):
        with open(gitignore, encoding="utf-8") as f:
            ignored = {ln.strip() for ln in f if ln.strip() and not ln.startswith("#")}
    c.check(not required or {".env", "/.env"} & ignored,
            "deploy/.gitignore keeps .env (the compose credentials) out of git", str(sorted(ignored)))

    tool = shutil.which("docker-compose")
    if not schema:
        pass
    elif tool:
        # Required variables get placeholders: the check is about the schema.
        env = dict(os.environ, **{v: "validate-placeholder" for v in required})
        r = subprocess.run([tool, "-f", os.path.join(deploy_dir, "compose.yaml"), "config", "-q"],
                           capture_output=True, text=True, env=env)
        c.check(r.returncode == 0, "docker-compose config -q (Compose schema)",
                (r.stderr or r.stdout).strip())
    else:
        c.check(not require_tools, "docker-compose installed for the schema check",
                "install Debian package docker-compose (scripts/setup.sh)")
    return command_lines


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
def pod_command_lines(where, pod):
    """(where, words) for every container's args, command, probes and hooks."""
    out = []
    for ctr in pod.get("initContainers", []) + pod.get("containers", []):
        name = f"{where} container {ctr.get('name')}"
        out.append((name + " args", [str(a) for a in ctr.get("args", [])]))
        out.append((name + " command", [str(a) for a in ctr.get("command", [])]))
        for probe in ("startupProbe", "readinessProbe", "livenessProbe"):
            out.append((f"{name} {probe}", [str(a) for a in ctr.get(probe, {}).get("exec", {}).get("command", [])]))
        for hook in ("preStop", "postStart"):
            out.append((f"{name} {hook}",
                        [str(a) for a in ctr.get("lifecycle", {}).get(hook, {}).get("exec", {}).get("command", [])]))
    return out


def secret_keys(s):
    return set(s.get("data", {}) or {}) | set(s.get("stringData", {}) or {})


def secret_file(path, mounts, vols, secrets):
    """(Secret name, key) of the file `path` in a Secret volume, else None."""
    for m in mounts.values():
        prefix = m["mountPath"].rstrip("/") + "/"
        if path and path.startswith(prefix):
            v = vols.get(m["name"], {}).get("secret")
            if v is None:
                return None
            rel = path[len(prefix):]
            items = v.get("items")
            if items:
                key = next((i["key"] for i in items if i.get("path") == rel), None)
            else:
                key = rel
            return v.get("secretName"), key
    return None


def check_k8s_env_passwords(c, where, ctr):
    for e in ctr.get("env", []):
        if e.get("name") in PASSWORD_VARIABLES:
            c.check("value" not in e and "secretKeyRef" in e.get("valueFrom", {}),
                    f"{where}: {e['name']} comes from a Secret (secretKeyRef), not a value", str(e))
        if e.get("name") == "TOF_CALIBRATION_STORE" and "value" in e:
            c.check(not (parse_dsn(str(e["value"])) or {}).get("password"),
                    f"{where}: TOF_CALIBRATION_STORE value holds no password", str(e["value"])[:60])


def check_store_from_secret(c, where, ctr, mounts, vols, secrets):
    """The tof-server container takes its PostgreSQL DSN from a Secret."""
    args = [str(a) for a in ctr.get("args", [])]
    env = {e.get("name"): e for e in ctr.get("env", [])}
    store_file = arg_value(args, "--calibration-store-file")
    store_env = env.get("TOF_CALIBRATION_STORE", {}).get("valueFrom", {}).get("secretKeyRef")
    c.check(arg_value(args, "--calibration-dir") is None
            and (store_file or store_env or arg_value(args, "--calibration-store")),
            f"{where}: names its calibration store (--calibration-store, --calibration-store-file "
            "or TOF_CALIBRATION_STORE; no --calibration-dir)", str(args))
    c.check(not (store_file and arg_value(args, "--calibration-store")),
            f"{where}: one of --calibration-store and --calibration-store-file")
    source = None
    if store_file:
        source = secret_file(store_file, mounts, vols, secrets)
    elif store_env:
        source = (store_env.get("name"), store_env.get("key"))
    ok = source is not None and source[0] in secrets and source[1] in secret_keys(secrets[source[0]])
    c.check(ok, f"{where}: the calibration store's DSN comes from a documented Secret key "
            "(--calibration-store-file in a Secret volume, or TOF_CALIBRATION_STORE from secretKeyRef)",
            f"{store_file or store_env} -> {source}")
    return source if ok else None


def check_podman_rendering(c, deploy_dir):
    """deploy/podman_kube.py (what deploy/smoke.sh plays) changes only what it says."""
    import tempfile
    sys.path.insert(0, deploy_dir)
    sys.dont_write_bytecode = True  # no __pycache__ in deploy/
    import podman_kube
    path = os.path.join(deploy_dir, "k8s", "deployment.yaml")
    with open(path) as f:
        original = yaml.safe_load(f)
    with tempfile.TemporaryDirectory() as secrets:
        for name in ("tof-calibration-store", "tof-server-token"):
            os.mkdir(os.path.join(secrets, name))
        try:
            with open(path) as f:
                rendered = podman_kube.render(yaml.safe_load(f), "localhost/tof-server:smoke",
                                              secrets)
        except SystemExit as e:
            c.check(False, "podman_kube.py renders the Deployment with the documented Secrets",
                    str(e))
            return
        pod = rendered["spec"]["template"]["spec"]
        c.check(rendered["spec"]["replicas"] == original["spec"]["replicas"],
                "podman_kube.py keeps the replica count")
        c.check(all(ct["image"] == "localhost/tof-server:smoke" and "ports" not in ct
                    for ct in pod["containers"]),
                "podman_kube.py sets the local image and drops the ports")
        vols = {v["name"]: v for v in pod["volumes"]}
        c.check(not any("secret" in v for v in vols.values()),
                "podman_kube.py leaves no secret volume")
        c.check(vols.get("token", {}).get("hostPath", {}).get("path")
                == os.path.join(secrets, "tof-server-token"),
                "podman_kube.py mounts the token Secret's directory")
        c.check("emptyDir" in vols.get("tls", {}),
                "podman_kube.py mounts an absent optional Secret as an empty directory")
        strip = lambda d: {k: v for k, v in d.items() if k not in ("containers", "volumes")}
        c.check(strip(pod) == strip(original["spec"]["template"]["spec"])
                and [{k: v for k, v in ct.items() if k not in ("image", "ports")}
                     for ct in pod["containers"]]
                == [{k: v for k, v in ct.items() if k not in ("image", "ports")}
                    for ct in original["spec"]["template"]["spec"]["containers"]],
                "podman_kube.py leaves every other pod and container field as written")


def check_k8s(c, deploy_dir, parsed, pg_image):
    c.section("Kubernetes manifests")
    k8s = {rel: docs for rel, docs in parsed.items() if rel.startswith("k8s" + os.sep)}
    objs = {}
    for rel, docs in k8s.items():
        for d in docs:
            if isinstance(d, dict) and "kind" in d and d.get("kind") != "Kustomization":
                objs.setdefault(d["kind"], []).append((rel, d))
    kinds = {"Deployment", "Service", "HorizontalPodAutoscaler", "NetworkPolicy", "Secret"}
    c.check(kinds <= set(objs), "Deployment, Service, HPA, NetworkPolicy, Secret shapes present",
            str(sorted(kinds - set(objs))))
    for kind, items in objs.items():
        for rel, d in items:
            c.check(bool(d.get("apiVersion")) and bool(d.get("metadata", {}).get("name")),
                    f"{rel}: {kind} has apiVersion and metadata.name")
    command_lines = []

    # Kustomizations: the base, the directories it includes, the overlays.
    kusts = {os.path.dirname(rel): docs[0] for rel, docs in k8s.items()
             if os.path.basename(rel) == "kustomization.yaml"}
    kust = kusts.get("k8s")
    ns = None
    included = {"k8s"}
    if c.check(bool(kust), "k8s/kustomization.yaml present"):
        ns = kust.get("namespace")
        res = kust.get("resources", [])
        base = os.path.join(deploy_dir, "k8s")
        missing = [r for r in res if not (os.path.isfile(os.path.join(base, r))
                                          or os.path.isfile(os.path.join(base, r, "kustomization.yaml")))]
        c.check(not missing, "kustomization resources exist (files, or directories with a kustomization)",
                str(missing))
        included |= {os.path.normpath(os.path.join("k8s", r)) for r in res
                     if os.path.isdir(os.path.join(base, r))}
        names = {i.get("name") for i in kust.get("images", [])}
        c.check("tof-server" in names and names <= {"tof-server", "tof-postgres"},
                "kustomization images: rewrites the tof-server image (and tof-postgres only)", str(names))
    for kdir, kz in sorted(kusts.items()):
        listed = {os.path.normpath(os.path.join(kdir, r)) for r in kz.get("resources", [])}
        listed |= {os.path.normpath(os.path.join(kdir, p["path"])) for p in kz.get("patches", []) if "path" in p}
        unlisted = [rel for rel in k8s if os.path.dirname(rel) == kdir and rel not in listed
                    and not rel.endswith(("kustomization.yaml", ".example.yaml"))]
        c.check(not unlisted, f"every manifest is listed in the kustomization ({kdir})", str(unlisted))
        if kdir in included and kdir != "k8s":
            c.check(kz.get("namespace") in (None, ns), f"{kdir}/kustomization.yaml: namespace {ns}",
                    str(kz.get("namespace")))
    for kind, items in objs.items():
        for rel, d in items:
            if kind != "Namespace" and os.path.dirname(rel) in included:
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
    command_lines += pod_command_lines("Deployment", pod)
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
    c.check(psc.get("fsGroup") == IMAGE_UID, "fsGroup lets the pod's user read its Secret files")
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
    pvcs = [n for n, v in vols.items() if "persistentVolumeClaim" in v]
    c.check(not pvcs, "the Deployment mounts no PersistentVolumeClaim (the replicas share PostgreSQL)",
            str(pvcs))

    secrets = {d["metadata"]["name"]: d for _, d in objs.get("Secret", [])}

    def check_secret_refs(where, pod_, ctr_):
        vols_ = {v["name"]: v for v in pod_.get("volumes", [])}
        for v in vols_.values():
            if "secret" in v:
                name = v["secret"]["secretName"]
                c.check(name in secrets, f"{where}: secret volume {v['name']} -> Secret {name} documented")
                keys = {i["key"] for i in v["secret"].get("items", [])}
                c.check(name in secrets and keys <= secret_keys(secrets[name]),
                        f"{where}: Secret {name} has the keys the volume maps", str(keys))
        for e in ctr_.get("env", []):
            ref = e.get("valueFrom", {}).get("secretKeyRef")
            if ref:
                c.check(ref["name"] in secrets and ref["key"] in secret_keys(secrets[ref["name"]]),
                        f"{where}: env {e['name']} -> Secret {ref['name']}/{ref['key']} documented")
        check_k8s_env_passwords(c, where, ctr_)

    check_secret_refs("Deployment", pod, ctr)
    store_source = check_store_from_secret(c, "Deployment", ctr, mounts, vols, secrets)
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
    selecting = [s for s in svcs if labels_match(s["spec"].get("selector", {}), pod_labels)]
    server_svcs = [s for s in selecting if s in headless]
    c.check(bool(selecting), "Service selects the server pods")
    if c.check(bool(server_svcs), "a headless Service (clusterIP: None) selects the server pods"):
        s = server_svcs[0]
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

    # The example database (k8s/postgres/), when it is part of the manifests.
    pg_labels, pg_port, pg_env = None, None, {}
    stss = objs.get("StatefulSet", [])
    if stss:
        pg_labels, pg_port, pg_env = check_postgres_statefulset(
            c, stss, svcs, secrets, pod_labels, pg_image, command_lines)

    server_nps = [(rel, n) for rel, n in objs.get("NetworkPolicy", [])
                  if labels_match(n["spec"]["podSelector"].get("matchLabels", {}), pod_labels)]
    c.check(bool(server_nps), "NetworkPolicy selects the server pods")
    for rel, np_ in server_nps:
        c.check("Ingress" in np_["spec"].get("policyTypes", []), "NetworkPolicy restricts ingress")
        allowed = {p.get("port") for rule in np_["spec"].get("ingress", []) for p in rule.get("ports", [])}
        c.check({ports.get("grpc"), ports.get("metrics")} <= allowed,
                "NetworkPolicy admits the grpc and metrics ports", str(allowed))
        if "Egress" in np_["spec"].get("policyTypes", []):
            egress = np_["spec"].get("egress", [])
            eg = {p.get("port") for rule in egress for p in rule.get("ports", [])}
            c.check(53 in eg, "NetworkPolicy egress still allows DNS")
            if pg_labels is not None:
                to_pg = [rule for rule in egress
                         if any(p.get("port") in (pg_port, "postgres") for p in rule.get("ports", []))
                         and any(labels_match(t.get("podSelector", {}).get("matchLabels", {}), pg_labels)
                                 and "namespaceSelector" not in t for t in rule.get("to", []))]
                c.check(bool(to_pg),
                        f"tof-server egress admits the postgres pods on the database port ({pg_port})",
                        str(egress))
    if pg_labels is not None:
        pg_nps = [n for _, n in objs.get("NetworkPolicy", [])
                  if labels_match(n["spec"]["podSelector"].get("matchLabels", {}), pg_labels)]
        if c.check(bool(pg_nps), "a NetworkPolicy selects the postgres pods"):
            for n in pg_nps:
                ingress = n["spec"].get("ingress", [])
                only_server = "Ingress" in n["spec"].get("policyTypes", []) and bool(ingress) and all(
                    rule.get("from") and all(set(f) == {"podSelector"} and
                                             labels_match(f["podSelector"].get("matchLabels", {}), pod_labels)
                                             for f in rule["from"])
                    and {p.get("port") for p in rule.get("ports", [])} in ({pg_port}, {"postgres"})
                    for rule in ingress)
                c.check(only_server, "postgres ingress only from the tof-server pods, on the database port",
                        str(ingress))

    # The documented DSN names the example database's Service, port, user, db.
    if store_source:
        dsn_text = str((secrets[store_source[0]].get("stringData") or {}).get(store_source[1], ""))
        dsn = parse_dsn(dsn_text)
        c.check(dsn is not None and bool(dsn.get("host")) and bool(dsn.get("dbname")),
                f"Secret {store_source[0]}/{store_source[1]} documents a libpq DSN (host, dbname)",
                dsn_text[:80])
        if dsn and pg_labels is not None:
            pg_svc = [s for s in headless if labels_match(s["spec"].get("selector", {}), pg_labels)]
            names = {s["metadata"]["name"] for s in pg_svc}
            host = str(dsn.get("host", "")).split(",")[0]
            labels = host.split(".")
            c.check(labels[0] in names or (len(labels) > 1 and labels[1] in names
                                           and re.fullmatch(r".+-\d+", labels[0]) is not None),
                    "the documented DSN's host is the postgres Service", f"{host} vs {sorted(names)}")
            svc_ports = {p.get("port") for s in pg_svc for p in s["spec"].get("ports", [])}
            c.check(dsn_port(dsn) == pg_port and dsn_port(dsn) in svc_ports,
                    "the documented DSN's port is the postgres Service's and container's port",
                    f"{dsn_port(dsn)} vs Service {sorted(svc_ports)}, container {pg_port}")
            c.check(dsn.get("user") == pg_env.get("POSTGRES_USER", "postgres")
                    and dsn.get("dbname") == pg_env.get("POSTGRES_DB", pg_env.get("POSTGRES_USER", "postgres")),
                    "the documented DSN's user and dbname are the StatefulSet's POSTGRES_USER and POSTGRES_DB",
                    f"{dsn.get('user')}/{dsn.get('dbname')} vs {pg_env}")

    for rel, pdb in objs.get("PodDisruptionBudget", []):
        c.check(labels_match(pdb["spec"]["selector"].get("matchLabels", {}), pod_labels),
                "PodDisruptionBudget selects the server pods")

    # Overlays: each kustomization's resources and patches must exist, and
    # JSON 6902 patches of the Deployment must apply and give a consistent pod.
    for kdir, kz in sorted(kusts.items()):
        if kdir == "k8s" or kdir in included:
            continue
        rel = os.path.join(kdir, "kustomization.yaml")
        base = os.path.join(deploy_dir, kdir)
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
            command_lines += pod_command_lines(rel, patched["spec"]["template"]["spec"])
    return command_lines


def check_postgres_statefulset(c, stss, svcs, secrets, server_labels, pg_image, command_lines):
    """The example database: returns (pod labels, port, env) of its pods."""
    if not c.check(len(stss) == 1, "one StatefulSet (the example PostgreSQL)"):
        return None, None, {}
    rel, sts = stss[0]
    spec = sts["spec"]
    tmpl = spec["template"]
    labels = tmpl["metadata"].get("labels", {})
    pod = tmpl["spec"]
    command_lines += pod_command_lines("StatefulSet", pod)
    c.check(labels_match(spec["selector"].get("matchLabels", {}), labels),
            "StatefulSet selector matches its pod labels")
    c.check(not labels_match(server_labels, labels) and not labels_match(labels, server_labels),
            "postgres pods and tof-server pods have distinct labels")
    ctrs = pod.get("containers", [])
    ctr = next((x for x in ctrs if "postgres" in x.get("name", "")), ctrs[0] if ctrs else {})
    env = {e["name"]: e for e in ctr.get("env", [])}
    env_values = {k: str(e["value"]) for k, e in env.items() if "value" in e}
    ports = {p.get("name"): p.get("containerPort") for p in ctr.get("ports", [])}
    port = ports.get("postgres")
    c.check(port is not None, "postgres container port named postgres", str(ports))
    c.check(int(env_values.get("PGPORT", POSTGRES_DEFAULT_PORT)) == port,
            "postgres PGPORT agrees with the container port", f"{env_values.get('PGPORT')} vs {port}")

    gov = [s for s in svcs if s["metadata"]["name"] == spec.get("serviceName")]
    c.check(bool(gov) and gov[0]["spec"].get("clusterIP") == "None"
            and labels_match(gov[0]["spec"].get("selector", {}), labels),
            "StatefulSet serviceName is a headless Service selecting its pods", str(spec.get("serviceName")))
    if gov:
        sp = {p.get("name"): p for p in gov[0]["spec"].get("ports", [])}
        pp = sp.get("postgres", {})
        c.check(pp.get("port") == port and pp.get("targetPort") in ("postgres", port),
                "postgres Service port targets the container's postgres port", str(pp))

    def pg_isready_port(probe):
        cmd = [str(w) for w in ctr.get(probe, {}).get("exec", {}).get("command", [])]
        if not cmd or os.path.basename(cmd[0]) != "pg_isready":
            return None
        p = arg_value(cmd, "-p") or arg_value(cmd, "--port") or env_values.get("PGPORT") or POSTGRES_DEFAULT_PORT
        return int(p)
    c.check(pg_isready_port("readinessProbe") == port,
            "postgres readinessProbe runs pg_isready on the postgres port",
            str(ctr.get("readinessProbe")))
    for probe in ("startupProbe", "livenessProbe"):
        if probe in ctr and "exec" in ctr[probe]:
            c.check(pg_isready_port(probe) == port, f"postgres {probe} runs pg_isready on the postgres port")

    psc = pod.get("securityContext", {})
    csc = ctr.get("securityContext", {})
    uid = pg_image.get("uid") or POSTGRES_UID
    c.check(psc.get("runAsNonRoot") is True and psc.get("runAsUser") == uid,
            f"postgres pod runs as non-root uid {uid} (the image's user)", str(psc))
    c.check(psc.get("fsGroup") == uid, "postgres fsGroup is the image's gid (data volume writable)")
    c.check(csc.get("allowPrivilegeEscalation") is False and "ALL" in csc.get("capabilities", {}).get("drop", []),
            "postgres container drops capabilities and privilege escalation")
    mounts = {m["name"]: m for m in ctr.get("volumeMounts", [])}
    vols = {v["name"]: v for v in pod.get("volumes", [])}
    claims = {t["metadata"]["name"]: t for t in spec.get("volumeClaimTemplates", [])}
    c.check(set(mounts) <= set(vols) | set(claims), "postgres: every volumeMount has a volume or claim",
            str(set(mounts) - set(vols) - set(claims)))
    paths = {m["mountPath"] for m in mounts.values()}
    c.check(csc.get("readOnlyRootFilesystem") is not True or {"/tmp", "/var/run/postgresql"} <= paths,
            "postgres read-only root file system has writable /tmp and /var/run/postgresql", str(paths))

    pgdata = env_values.get("PGDATA", pg_image.get("pgdata") or "/var/lib/postgresql/data")
    data_mounts = [m["mountPath"] for n, m in mounts.items() if n in claims]
    c.check(any(pgdata.startswith(mp.rstrip("/") + "/") for mp in data_mounts),
            "PGDATA is a subdirectory of a volumeClaimTemplate's mount (its root may hold lost+found)",
            f"{pgdata} vs {data_mounts}")
    for name, t in claims.items():
        c.check("storage" in t["spec"].get("resources", {}).get("requests", {})
                and "ReadWriteOnce" in t["spec"].get("accessModes", []),
                f"volumeClaimTemplate {name}: ReadWriteOnce, requests storage")

    pw_file = env_values.get("POSTGRES_PASSWORD_FILE")
    pw_ref = env.get("POSTGRES_PASSWORD", {}).get("valueFrom", {}).get("secretKeyRef")
    source = secret_file(pw_file, mounts, vols, secrets) if pw_file else \
        (pw_ref.get("name"), pw_ref.get("key")) if pw_ref else None
    c.check(source is not None and source[0] in secrets and source[1] in secret_keys(secrets[source[0]])
            and "POSTGRES_PASSWORD" not in env_values,
            "postgres password comes from a documented Secret key (POSTGRES_PASSWORD_FILE or secretKeyRef)",
            f"{pw_file or pw_ref} -> {source}")
    for v in vols.values():
        if "secret" in v:
            name = v["secret"]["secretName"]
            c.check(name in secrets, f"StatefulSet: secret volume {v['name']} -> Secret {name} documented")
            keys = {i["key"] for i in v["secret"].get("items", [])}
            c.check(name in secrets and keys <= secret_keys(secrets[name]),
                    f"StatefulSet: Secret {name} has the keys the volume maps", str(keys))
    check_k8s_env_passwords(c, "StatefulSet", ctr)

    res = ctr.get("resources", {})
    c.check("memory" in res.get("requests", {}) and "memory" in res.get("limits", {}),
            "postgres resource requests and limits for memory", str(res))
    pre = " ".join(str(w) for w in ctr.get("lifecycle", {}).get("preStop", {}).get("exec", {}).get("command", []))
    c.check(re.search(r"pg_ctl\b.*-m\s*fast", pre) is not None,
            "postgres preStop stops fast (pg_ctl -m fast: SIGTERM would wait for every client)", pre)
    t = re.search(r"-t\s*(\d+)", pre)
    c.check(pod.get("terminationGracePeriodSeconds", 30) > (int(t.group(1)) if t else 60),
            "postgres terminationGracePeriodSeconds exceeds the preStop's pg_ctl -t",
            f"{pod.get('terminationGracePeriodSeconds')} vs {t and t.group(1)}")
    return labels, port, env_values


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
    check_store_from_secret(c, rel, ctr, {m["name"]: m for m in mounts}, vols, secrets)


# ------------------------------------------------------ no password in argv
def check_no_passwords(c, command_lines):
    """Arguments show in `ps`, in the runtime's inspect output and in logs."""
    c.section("no password on any command line")
    c.check(bool(command_lines), "command lines collected from the Dockerfiles, compose and Kubernetes")
    found = [f"{where}: {why}" for where, words in command_lines for why in password_findings(words)]
    c.check(not found, "no password in any command line, argument, probe or hook", "; ".join(found))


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
        pg_image = check_postgres_dockerfile(c, d)
        lines = docker.get("command_lines", []) + pg_image.get("command_lines", [])
        lines += check_compose(c, d, parsed, a.require_tools, schema=not a.skip_compose_schema) or []
        check_prometheus(c, d, a.require_tools)
        lines += check_k8s(c, d, parsed, pg_image) or []
        check_podman_rendering(c, d)
        check_no_passwords(c, lines)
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
