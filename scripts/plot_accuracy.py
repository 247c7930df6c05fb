#!/usr/bin/env python3
"""Plots the accuracy harness's CSV output (tof-accuracy --out-dir DIR).

Writes accuracy-frequencies.png (Table I), accuracy-snr.png (Fig. 13) and
accuracy-timing.png (Fig. 12) into --out-dir. Uses Debian's
python3-matplotlib; no other dependency.
"""
import argparse
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def num(value):
    return float(value) if value not in ("", None) else float("nan")


def plot_frequencies(rows, out):
    n = [int(r["N"]) for r in rows]
    fig, ax = plt.subplots(figsize=(5.5, 4))
    ax.plot(n, [num(r["MP cm"]) for r in rows], "o-", label="matrix pencil")
    ax.plot(n, [num(r["IDFT cm"]) for r in rows], "s-", label="IDFT")
    ax.plot(n, [num(r["MP+polish cm"]) for r in rows], "^-", label="MP + polish")
    ax.plot(n, [num(r["paper MP cm"]) for r in rows], "o:", color="gray",
            label="paper MP")
    ax.plot(n, [num(r["paper IDFT cm"]) for r in rows], "s:", color="silver",
            label="paper IDFT")
    ax.plot(n, [num(r["CRLB cm"]) for r in rows], "k--", label="CRLB")
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xticks(n, [str(v) for v in n])
    ax.set_xlabel("number of frequencies N")
    ax.set_ylabel("depth RMSE (cm)")
    ax.set_title("Table I: single target, simulated sensor")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


COLORS = {2: "tab:purple", 4: "tab:blue", 8: "tab:orange", 16: "tab:green"}


def plot_snr(rows, out):
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for ax, paths in zip(axes, ("1", "2")):
        for n in sorted({int(r["N"]) for r in rows}):
            sel = [r for r in rows if r["paths"] == paths and int(r["N"]) == n
                   and r["pencil cm"] != ""]
            if not sel:
                continue
            snr = [num(r["SNR dB"]) for r in sel]
            color = COLORS.get(n)
            ax.plot(snr, [num(r["pencil cm"]) for r in sel], "o-",
                    color=color, label=f"MP, N = {n}")
            ax.plot(snr, [num(r["polish cm"]) for r in sel], "^--",
                    color=color, alpha=0.7, label=f"polish, N = {n}")
            ax.plot(snr, [num(r["CRLB cm"]) for r in sel], ":",
                    color=color, alpha=0.7)
        ax.set_yscale("log")
        ax.set_xlabel("SNR (dB)")
        ax.set_title("one path" if paths == "1" else "two paths (first path)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    axes[0].set_ylabel("depth RMSE (cm); dotted: CRLB")
    fig.suptitle("Fig. 13: RMSE versus SNR (ideal model, white noise)")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def plot_timing(rows, out):
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, paths in zip(axes, ("1", "2")):
        sel = [r for r in rows if r["paths"] == paths]
        idft = [r for r in sel if r["method"] == "IDFT"]
        ax.plot([num(r["time us"]) for r in idft],
                [num(r["MAE 1st cm"]) for r in idft], "s-", label="IDFT (lambda)")
        for r in idft:
            ax.annotate(r["lambda"], (num(r["time us"]), num(r["MAE 1st cm"])),
                        fontsize=6, xytext=(2, 2), textcoords="offset points")
        for r in sel:
            if r["method"] != "IDFT":
                ax.plot(num(r["time us"]), num(r["MAE 1st cm"]), "o",
                        markersize=8, label=r["method"])
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("compute time per pixel (us, one thread)")
        ax.set_ylabel("first-path MAE (cm)")
        ax.set_title("one path" if paths == "1" else "two paths")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Fig. 12: MAE versus compute time")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--csv-dir", required=True,
                        help="directory with tof-accuracy's CSV files")
    parser.add_argument("--out-dir", required=True, help="where PNGs go")
    args = parser.parse_args()
    os.makedirs(args.out_dir, exist_ok=True)
    jobs = [
        ("table1_frequencies.csv", plot_frequencies, "accuracy-frequencies.png"),
        ("fig13_snr.csv", plot_snr, "accuracy-snr.png"),
        ("fig12_timing.csv", plot_timing, "accuracy-timing.png"),
    ]
    missing = False
    for name, fn, png in jobs:
        path = os.path.join(args.csv_dir, name)
        if not os.path.exists(path):
            print(f"plot_accuracy: {path} is missing; run tof-accuracy first",
                  file=sys.stderr)
            missing = True
            continue
        fn(read(path), os.path.join(args.out_dir, png))
    return 1 if missing else 0


if __name__ == "__main__":
    sys.exit(main())
