#!/usr/bin/env python3
"""Mutation check: does the test suite notice when a rule is broken?

Applies each mutation below to the source tree, one at a time (a small edit
that breaks one promise: drop a validation, swap a sign, skip a refinement,
remove an fsync, ...), rebuilds the targets its tests need in BUILD_DIR, runs
those tests, and restores the file. A mutation is KILLED when a test fails,
SURVIVED when every test passes (the suite would not notice the bug), and
BROKEN when it does not compile. A test that hangs under a mutation (a
frame never re-sent is waited for) fails at ctest's 60 s timeout. First the unmodified tree is built and each
mutation's tests are run on it: a regex that selects no test, or tests that
fail unmodified, would make every verdict meaningless, so the script stops
there. Prints one line per mutation and a summary; exits 1 if any mutation
survived.

  scripts/mutation_check.py [--build-dir build] [--only NAME ...] [--list]

Not part of ctest (each mutation costs a rebuild). The build directory must
be configured already (scripts/setup.sh); it is rebuilt clean at the end.
"""

import argparse
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# name, file, text to replace (must occur exactly once), replacement,
# build targets, ctest -R regex.
MUTATIONS = [
    ("decode-imaginary-sign", "core/src/decode.cc",
     "im = static_cast<double>(v[3]) - v[2];",
     "im = static_cast<double>(v[2]) - v[3];",
     ["core_decode_test", "core_pipeline_test"], "Decode|Pipeline"),
    ("irf-not-folded", "core/src/refinement_chain.cc",
     "folded_.array().colwise() /= calibration_->irf_gains.array();",
     "(void)0;",
     ["core_pipeline_test", "core_fast_pipeline_test"], "Pipeline|FastPipeline"),
    ("pdf-sc-uses-plain-matrix", "core/src/refinement_chain.cc",
     "return r == Refinement::kSelfCompensation ? c.compensation\n"
     "                                            : c.pdf_compensation;",
     "return c.compensation;",
     ["core_pipeline_test", "core_fast_pipeline_test"], "Pipeline|FastPipeline"),
    ("polish-not-last-accepted", "core/src/refinement_chain.cc",
     "if (r == Refinement::kPolish && i + 1 != chain.size()) {",
     "if (false) {",
     ["core_pipeline_test", "wire_test"], "Pipeline|StreamConfig"),
    ("polish-skipped", "core/src/pipeline.cc",
     "          if (polish) {\n            // The coefficients the estimates were solved for.",
     "          if (false) {\n            // The coefficients the estimates were solved for.",
     ["core_pipeline_test", "server_test"], "Pipeline|ServerTest"),
    ("array-byte-count-not-checked", "proto/wire/src/array_codec.cc",
     "if (bytes != array.data().size()) {",
     "if (bytes > array.data().size()) {",
     ["wire_test"], "ArrayCodec|RawFrameCodec"),
    ("token-prefix-accepted", "server/src/auth.cc",
     "if (a.size() != b.size()) return false;",
     "if (a.size() > b.size()) return false;",
     ["auth_test", "calibration_service_test"], "WriteAuthorizer|CalibrationService"),
    ("store-file-fsync-removed", "server/src/directory_calibration_store.cc",
     'if (fs_.Fsync(fd.get(), temp_path) != 0) return fail("fsync");',
     "",
     ["directory_calibration_store_test"], "DirectoryCalibrationStore"),
    ("store-dir-fsync-removed", "server/src/directory_calibration_store.cc",
     "  fs_.Unlink(temp_path);\n  return SyncDirectory(id_dir);",
     "  fs_.Unlink(temp_path);\n  return grpc::Status::OK;",
     ["directory_calibration_store_test"], "DirectoryCalibrationStore"),
    ("store-overwrites-with-rename", "server/src/directory_calibration_store.cc",
     "if (fs_.Link(temp_path, final_path) != 0) {",
     "if (::rename(temp_path.c_str(), final_path.c_str()) != 0) {",
     ["directory_calibration_store_test", "directory_replicas_test", "tof-server"],
     "DirectoryCalibrationStore|DirectoryReplicas"),
    ("store-no-tombstone", "server/src/directory_calibration_store.cc",
     "tombstones.insert(v);",
     "(void)v;",
     ["directory_calibration_store_test"], "DirectoryCalibrationStore"),
    ("postgres-no-notify", "server/src/postgres_calibration_store.cc",
     's = conn->Exec("SELECT pg_notify($1, $2)",',
     's = conn->Exec("SELECT $1, $2",',
     ["postgres_calibration_store_test"], "PostgresStore"),
    ("session-ignores-pinned-version", "server/src/session.cc",
     "s.settings.calibration_version, &entry);",
     "0, &entry);",
     ["server_test", "tof-server", "postgres_replicas_test"], "ServerTest|PostgresReplicas"),
    ("failover-resends-nothing", "client/src/stream_ledger.cc",
     "for (const InFlight& f : in_flight_) out.push_back(f.request);",
     "",
     ["client_unit_test"], "StreamRunner|AsyncStreamRunner"),
    ("failover-does-not-pin-version", "client/src/stream_ledger.cc",
     "out.set_calibration_version(ledger.calibration_version());",
     "(void)ledger;",
     ["client_unit_test"], "StreamRunner"),
    ("admission-one-stream-too-many", "server/src/reconstruction_service.cc",
     "} else if (streams_.size() >= max_streams_) {",
     "} else if (streams_.size() > max_streams_) {",
     ["server_admission_test"], "ServerAdmission"),
    ("budget-never-full", "server/src/in_flight_budget.cc",
     "if (taken_ + bytes <= budget_bytes_) {",
     "if (true) {",
     ["in_flight_budget_test", "server_admission_test"], "InFlightBudget|ServerAdmission"),
    ("bearer-scheme-not-checked", "server/src/auth.cc",
     "if (value.substr(0, kBearerPrefix.size()) != kBearerPrefix) {",
     "if (false) {",
     ["auth_test", "calibration_service_test"], "WriteAuthorizer|CalibrationService"),
]


def run(cmd, **kw):
    return subprocess.run(cmd, cwd=ROOT, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, **kw)


def failed_tests(ctest_output):
    """The names ctest lists under 'The following tests FAILED:'."""
    names, listing = [], False
    for line in ctest_output.splitlines():
        if line.startswith("The following tests FAILED:"):
            listing = True
        elif listing and " - " in line:
            names.append(line.split(" - ", 1)[1].split(" (")[0].strip())
    return names


def baseline(build_dir, chosen):
    """The unmodified tree: every mutation's tests exist and pass."""
    targets = sorted({t for m in chosen for t in m[4]})
    build = run(["cmake", "--build", build_dir, "-j2", "--target", *targets])
    if build.returncode != 0:
        print(build.stdout[-4000:])
        print("baseline: the unmodified tree does not build")
        return False
    for regex in sorted({m[5] for m in chosen}):
        listed = run(["ctest", "--test-dir", build_dir, "-N", "-R", regex])
        count = sum(1 for line in listed.stdout.splitlines() if line.strip().startswith("Test"))
        if count == 0:
            print(f"baseline: ctest -R '{regex}' selects no test")
            return False
        tests = run(["ctest", "--test-dir", build_dir, "-R", regex, "-j2", "--timeout", "60"])
        if tests.returncode != 0:
            print(tests.stdout[-4000:])
            print(f"baseline: ctest -R '{regex}' fails on the unmodified tree")
            return False
        print(f"baseline: ctest -R '{regex}': {count} tests pass", flush=True)
    return True


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--build-dir", default=os.environ.get("TOF_BUILD_DIR", "build"))
    ap.add_argument("--only", nargs="*", help="run only these mutations")
    ap.add_argument("--list", action="store_true", help="list the mutations")
    args = ap.parse_args()
    chosen = [m for m in MUTATIONS if not args.only or m[0] in args.only]
    if args.list:
        for m in chosen:
            print(f"{m[0]:34} {m[1]}")
        return 0
    if not baseline(args.build_dir, chosen):
        return 2
    results = []
    for name, path, old, new, targets, regex in chosen:
        full = os.path.join(ROOT, path)
        original = open(full).read()
        if original.count(old) != 1:
            print(f"{name:34} STALE (the text to mutate occurs {original.count(old)} times in {path})")
            results.append((name, "STALE"))
            continue
        t0 = time.time()
        caught_by = []
        try:
            with open(full, "w") as f:
                f.write(original.replace(old, new))
            build = run(["cmake", "--build", args.build_dir, "-j2", "--target", *targets])
            if build.returncode != 0:
                verdict = "BROKEN"
            else:
                tests = run(["ctest", "--test-dir", args.build_dir, "-R", regex, "-j2",
                             "--timeout", "60"])
                verdict = "KILLED" if tests.returncode != 0 else "SURVIVED"
                caught_by = failed_tests(tests.stdout)
        finally:
            with open(full, "w") as f:
                f.write(original)
        by = f" by {', '.join(caught_by[:2])}" if verdict == "KILLED" and caught_by else ""
        print(f"{name:34} {verdict:8} ({time.time() - t0:.0f} s){by}", flush=True)
        results.append((name, verdict))
    print("restoring the build ...", flush=True)
    run(["cmake", "--build", args.build_dir, "-j2"])
    survived = [n for n, v in results if v == "SURVIVED"]
    print(f"mutations: {len(results)}, killed {sum(v == 'KILLED' for _, v in results)}, "
          f"survived {len(survived)}, broken {sum(v == 'BROKEN' for _, v in results)}, "
          f"stale {sum(v == 'STALE' for _, v in results)}")
    for n in survived:
        print("SURVIVED:", n)
    return 1 if survived else 0


if __name__ == "__main__":
    sys.exit(main())
