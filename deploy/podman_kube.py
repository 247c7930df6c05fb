#!/usr/bin/env python3
"""Renders deploy/k8s/deployment.yaml for `podman kube play` (podman 4.3).

Reads the Deployment that `kubectl apply -k deploy/k8s` would apply and writes
it to stdout with the few changes podman 4.3 needs to run it; every change is
printed to stderr. Everything else (replicas, args, resources, the security
context, probes, volume mounts, the termination grace period) is played as
written, so a smoke test of the output exercises the manifest itself.

  deploy/podman_kube.py --image localhost/tof-server:smoke \\
      --secrets-dir /tmp/secrets [--deployment deploy/k8s/deployment.yaml]

The changes:
  * image: the kustomization's `images:` entry names a registry; the locally
    built image is used instead;
  * ports: podman 4.3 publishes every containerPort on the host (Kubernetes
    does not), so two replicas would collide on the host; the ports are
    dropped and each pod is reached at its own IP on podman's kube network;
  * secret volumes: podman 4.3 writes a Secret's base64 text, not its
    decoded bytes, into the mounted files (and panics when `optional` is
    unset); each secret volume becomes a hostPath directory
    SECRETS_DIR/<secretName>, holding one file per key, which the caller fills
    like `kubectl create secret generic --from-file` would. An optional
    secret whose directory does not exist becomes an empty directory, as
    Kubernetes mounts it.
Objects podman cannot run (Namespace, Service, HorizontalPodAutoscaler,
PodDisruptionBudget, NetworkPolicy, StatefulSet) are not part of the output.
"""

import argparse
import os
import sys

import yaml

HERE = os.path.dirname(os.path.abspath(__file__))


def note(msg):
    print(f"podman_kube: {msg}", file=sys.stderr)


def render(deployment, image, secrets_dir):
    if deployment.get("kind") != "Deployment":
        raise SystemExit(f"podman_kube: expected kind Deployment, got {deployment.get('kind')!r}")
    pod = deployment["spec"]["template"]["spec"]
    for c in pod["containers"]:
        note(f"container {c['name']}: image {c['image']} -> {image}")
        c["image"] = image
        if c.pop("ports", None):
            note(f"container {c['name']}: ports dropped (podman 4.3 would publish them on the host)")
    for v in pod.get("volumes", []):
        secret = v.get("secret")
        if secret is None:
            continue
        path = os.path.join(secrets_dir, secret["secretName"])
        del v["secret"]
        if os.path.isdir(path):
            v["hostPath"] = {"path": path, "type": "Directory"}
            note(f"volume {v['name']}: Secret {secret['secretName']} -> hostPath {path}")
        elif secret.get("optional"):
            v["emptyDir"] = {}
            note(f"volume {v['name']}: optional Secret {secret['secretName']} absent -> emptyDir")
        else:
            raise SystemExit(f"podman_kube: volume {v['name']}: Secret {secret['secretName']} "
                             f"is required but {path} is not a directory")
    return deployment


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--image", required=True, help="local image to run, e.g. localhost/tof-server:smoke")
    ap.add_argument("--secrets-dir", required=True,
                    help="directory with one subdirectory per Secret (files = keys)")
    ap.add_argument("--deployment", default=os.path.join(HERE, "k8s", "deployment.yaml"),
                    help="the Deployment manifest (default: deploy/k8s/deployment.yaml)")
    args = ap.parse_args()
    with open(args.deployment) as f:
        deployment = yaml.safe_load(f)
    yaml.safe_dump(render(deployment, args.image, args.secrets_dir), sys.stdout, sort_keys=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())
