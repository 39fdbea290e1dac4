"""Benchmark: the command line's wall time against the imports it cannot avoid (issue 11).

    python benchmarks/bench_cli_startup.py               # best of 7, the horse 328×400 mask
    python benchmarks/bench_cli_startup.py --repeat 5 --importtime

In one run, each a fresh process, interleaved (so that the load of a shared machine falls on
all three alike), the best of `--repeat` wall times of

    (a) python -c "import numpy, scipy.ndimage, skimage.measure, triangle, meshio"
    (b) python -m morphomesh horse.png -o mesh.msh -q
    (c) the same with --overlay overlay.png

and the goal's figures: b / a (goal <= 2) and c - b (goal < 0.5 s). The image is scikit-image's
horse (328×400), saved as a PNG mask. The morphomesh run is the copy beside this script (its
``src`` first on PYTHONPATH), its bytecode cached as an installed package's would be
(`--no-bytecode-cache`: compiled in every process, as under PYTHONDONTWRITEBYTECODE=1). With
`--importtime`, also the modules the plain command imports beyond (a), by their own import time
(``python -X importtime``), the largest first.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BASELINE = "import numpy, scipy.ndimage, skimage.measure, triangle, meshio"
SRC = Path(__file__).resolve().parent.parent / "src"


def _env(bytecode: bool, src: Path) -> dict:
    env = dict(os.environ)
    if bytecode:  # as an installed package: compiled once, then read from __pycache__
        env.pop("PYTHONDONTWRITEBYTECODE", None)
    else:  # every morphomesh module compiled from source in every process
        env["PYTHONDONTWRITEBYTECODE"] = "1"
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(src), env.get("PYTHONPATH")) if p)
    return env


def _wall(cmd: list[str], env: dict) -> float:
    t = time.perf_counter()
    out = subprocess.run(cmd, env=env, capture_output=True, text=True)
    dt = time.perf_counter() - t
    if out.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({out.returncode}):\n{out.stderr}")
    return dt


def _importtime(cmd: list[str], env: dict) -> dict[str, int]:
    """Module -> its own import time (µs), from ``-X importtime``."""
    out = subprocess.run(
        [cmd[0], "-X", "importtime", *cmd[1:]], env=env, capture_output=True, text=True
    )
    own = {}
    for line in out.stderr.splitlines():
        if not line.startswith("import time:") or "self [us]" in line:
            continue
        self_us, _cumulative, name = line[len("import time:") :].split("|")
        own[name.strip()] = int(self_us)
    return own


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=7, help="runs of each command (best is shown)")
    ap.add_argument("--importtime", action="store_true", help="list what (b) imports beyond (a)")
    ap.add_argument("--top", type=int, default=25, help="modules shown with --importtime")
    ap.add_argument(
        "--src", type=Path, default=SRC, help="the morphomesh sources run (default: %(default)s)"
    )
    ap.add_argument(
        "--no-bytecode-cache",
        action="store_true",
        help="as with PYTHONDONTWRITEBYTECODE=1 and no __pycache__: morphomesh's modules are "
        "compiled in every process (by default they are cached, as in an installed package)",
    )
    args = ap.parse_args(argv)

    import numpy as np
    from PIL import Image
    from skimage import data

    env = _env(not args.no_bytecode_cache, args.src.resolve())
    if args.no_bytecode_cache:
        cache = args.src / "morphomesh"
        for d in [cache / "__pycache__", *cache.glob("*/__pycache__")]:
            for f in d.glob("*.pyc"):
                f.unlink()
    py = sys.executable
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        image = tmp / "horse.png"
        mask = ~data.horse().astype(bool)
        Image.fromarray(mask.astype(np.uint8) * 255).save(image)
        cmds = {
            "a imports": [py, "-c", BASELINE],
            "b plain": [py, "-m", "morphomesh", str(image), "-o", str(tmp / "m.msh"), "-q"],
            "c overlay": [py, "-m", "morphomesh", str(image), "-o", str(tmp / "m.msh"), "-q",
                          "--overlay", str(tmp / "o.png")],
        }  # fmt: skip
        for cmd in cmds.values():  # warm the file cache and the numba / pyc caches
            _wall(cmd, env)
        times: dict[str, list[float]] = {k: [] for k in cmds}
        for _ in range(args.repeat):
            for k, cmd in cmds.items():
                times[k].append(_wall(cmd, env))
        if args.importtime:
            base = _importtime(cmds["a imports"], env)
            plain = _importtime(cmds["b plain"], env)
    best = {k: min(v) for k, v in times.items()}
    how = "compiled in every run" if args.no_bytecode_cache else "bytecode cached"
    print(
        f"horse {mask.shape[0]}×{mask.shape[1]}, morphomesh {how}, best of {args.repeat} "
        "(median in brackets)"
    )
    for k, v in times.items():
        print(f"  {k:<10} {best[k]:6.3f} s  ({np.median(v):.3f} s)")
    ratio = best["b plain"] / best["a imports"]
    extra = best["c overlay"] - best["b plain"]
    print(f"b / a = {ratio:.2f} (goal <= 2)   c - b = {extra:.3f} s (goal < 0.5 s)")
    if args.importtime:
        more = {m: us for m, us in plain.items() if m not in base}
        total = sum(more.values())
        print(f"\n(b) imports {len(more)} modules beyond (a), {total / 1e3:.0f} ms of own time:")
        for m, us in sorted(more.items(), key=lambda kv: -kv[1])[: args.top]:
            print(f"  {us / 1e3:7.1f} ms  {m}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
