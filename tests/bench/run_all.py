"""Run every benchmark and validation (``make bench``) and print their tables.

One BLAS thread (environment variables set here, before numpy is imported; threadpoolctl
too if installed) and the process pinned to one core, so per-solve timings are comparable
between machines and runs. The machine is printed first; at the end everything is printed
again as one markdown block for docs/performance.md and docs/validation.md.

    python tests/bench/run_all.py            # everything
    python tests/bench/run_all.py --quick    # 50 targets, 10 for ikpy (a smoke run)
"""

from __future__ import annotations

import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import machine  # noqa: E402

machine.limit_threads()  # before numpy
machine.pin_one_core()
machine.limit_blas_runtime()

import bench_aims  # noqa: E402
import bench_analysis  # noqa: E402
import bench_big_product  # noqa: E402
import bench_body  # noqa: E402
import bench_drag  # noqa: E402
import bench_fitting  # noqa: E402
import bench_ik  # noqa: E402
import bench_live  # noqa: E402
import bench_motion  # noqa: E402
import bench_native_loaders  # noqa: E402
import validate_icl  # noqa: E402

MODULES = (("bench_ik", bench_ik), ("validate_icl", validate_icl),
           ("bench_analysis", bench_analysis), ("bench_live", bench_live),
           ("bench_drag", bench_drag), ("bench_aims", bench_aims),
           ("bench_big_product", bench_big_product), ("bench_motion", bench_motion),
           ("bench_native_loaders", bench_native_loaders), ("bench_fitting", bench_fitting),
           ("bench_body", bench_body))


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    header = machine.machine_markdown()
    print("# Ergonomics Workbench benchmarks\n")
    print(header, "\n", flush=True)
    sections, failed = [], []
    for name, mod in MODULES:
        print(f"\n===== {name} =====", flush=True)
        t0 = time.perf_counter()
        try:
            if name == "bench_ik" and "--quick" in argv:
                md = mod.main(n_targets=50, n_ikpy=10)
            else:
                md = mod.main()
        except Exception as exc:
            import traceback

            traceback.print_exc()
            failed.append(name)
            md = f"## {name}\n\nFAILED: {type(exc).__name__}: {exc}\n"
        dt = time.perf_counter() - t0
        print(md, flush=True)
        print(f"({name}: {dt:.1f} s)", flush=True)
        sections.append(md)
    print("\n\n===== markdown (paste into docs/performance.md / docs/validation.md) =====\n")
    print("# Benchmarks\n")
    print(header + "\n")
    print("\n\n".join(sections))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
