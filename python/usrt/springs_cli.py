"""``usrt-springs``: choose the extension springs of a tail (docs/model.md section 6) and
print them as a table like the paper's Table 2, or as JSON.

Exit status: 0 on success, 2 for bad input (nothing is written), 1 when an
optimisation failed, gave stiffnesses that are not finite, or a design fails its spring
checks (the table says which), 141 when standard output was closed (``| head``).
"""

import argparse
import json
import os
import sys

import numpy as np

from usrt import __version__, _core
from usrt.blas_threads import add_argument as add_blas_threads, small_solves
from usrt.closed_pipe import run_to_closed_pipe
from usrt.errors import InputError
from usrt.parameter_file import load_parameters
from usrt.springs import METHODS, RULES, SpringDesignError, design


def build_parser():
    p = argparse.ArgumentParser(
        prog="usrt-springs",
        description="Choose extension-spring stiffnesses k_ex (N/m) for a USRT: zero actuation, or "
        "minimal cable tension over a vertical (pitch) or horizontal (yaw) sweep to the stops.",
    )
    p.add_argument("--version", action="version", version=f"usrt-springs (usrt) {__version__}")
    p.add_argument("--method", choices=METHODS + ("all",), default="all", help="default: all")
    c = p.add_mutually_exclusive_group()
    c.add_argument("--constrained", dest="constraint", action="store_const", const="constrained",
                   help="only the optimisations with k >= 0 (vertical, horizontal)")
    c.add_argument("--unconstrained", dest="constraint", action="store_const", const="unconstrained",
                   help="only the optimisations without bounds (k < 0: the spring belongs below the joint)")
    p.add_argument("--params", metavar="FILE.toml", help="override any usrt.Parameters field")
    p.add_argument("--weights", action="append", default=[], metavar="[SEG:]WM,WD[,WMB,WDB]",
                   help="objective weights (magnitude, difference; horizontal: cable A then B), for all "
                   "segments or, with SEG: (1-based), one; repeatable; default 1")
    p.add_argument("--points", type=int, default=101, help="quadrature points over the sweep (default 101)")
    p.add_argument("--rule", choices=RULES, default="simpson", help="quadrature rule (default simpson)")
    p.add_argument("--allowed-extension", type=float, metavar="M",
                   help="extension the springs allow, m: checked against each joint's range")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    add_blas_threads(p)
    p.add_argument("--plot", metavar="OUT.png", help="tension profiles per segment for each method")
    return p


def parse_weights(specs, n_segments):
    """(n_segments, 2 cables, 2) weights from --weights strings."""
    w = np.ones((n_segments, 2, 2))
    for spec in specs:
        seg, _, values = spec.rpartition(":")
        try:
            v = [float(x) for x in values.split(",")]
            rows = range(n_segments) if not seg else [int(seg) - 1]
        except ValueError:
            raise InputError(f"--weights {spec!r}: expected numbers like 1,0.5 or 2:1,0.5") from None
        if len(v) not in (2, 4) or any(not np.isfinite(x) or x < 0 for x in v):
            raise InputError(f"--weights {spec!r}: expected 2 or 4 finite weights >= 0")
        if not any(x > 0 for x in v):
            raise InputError(f"--weights {spec!r}: every weight is 0, so every stiffness would be optimal; "
                             f"give at least one weight > 0")
        for s in rows:
            if not 0 <= s < n_segments:
                raise InputError(f"--weights {spec!r}: segment {s + 1} is not in 1..{n_segments}")
            w[s, 0] = v[:2]
            w[s, 1] = v[2:] if len(v) == 4 else v[:2]
    return w


def runs(method, constraint):
    out = []
    for m in (METHODS if method == "all" else (method,)):
        if m == "zero":
            out.append((m, True))
            continue
        for constrained in (False, True):
            if constraint == "constrained" and not constrained or constraint == "unconstrained" and constrained:
                continue
            out.append((m, constrained))
    return out


def label(d):
    if d.method == "zero":
        return "zero"
    return f"{d.method} ({'k>=0' if d.constrained else 'free'})"


def _term(weight, value):
    return f"{value:.3f}" if weight == 1 else f"{weight:g}*{value:.3f}"


def table(designs, n_links, weights=None):
    """The text report; ``weights`` (n_segments, 2 cables, 2) as the designs used them
    (default 1), so that each objective line is the weighted sum it prints."""
    cols = [label(d) for d in designs]
    width = max(14, *(len(c) + 2 for c in cols))
    lines = ["extension-spring stiffness k_ex, N/m", "joint" + "".join(c.rjust(width) for c in cols)]
    for i in range(n_links):
        lines.append(f"{i + 1:>5}" + "".join(f"{d.k[i]:{width}.1f}" for d in designs))
    lines.append("")
    lines.append("objective per segment (weighted magnitude + difference terms, N)")
    for d in designs:
        parts = []
        for s in d.segments:
            w = np.ones((2, 2)) if weights is None else weights[s.segment - 1]
            terms = " + ".join(f"{_term(w[x, 0], s.magnitude[c])} + {_term(w[x, 1], s.difference[c])}"
                               + (f" [{c}]" if c != "T" else "") for x, c in enumerate(s.magnitude))
            parts.append(f"segment {s.segment}: {s.objective:.3f} = {terms}")
        lines.append(f"  {label(d)} ({d.sweep} sweep): " + "; ".join(parts))
    failing = [(d, c) for d in designs for c in d.checks if not c.passes]
    lines.append("")
    if failing:
        lines.append("spring checks failed:")
        for d, c in failing:
            why = []
            if not c.fits_length:
                why.append(f"unloaded length {c.unloaded_length * 1e3:.1f} mm >= shortest {c.length_min * 1e3:.1f} mm")
            if c.fits_extension is False:
                why.append(f"extension range {c.extension_range * 1e3:.1f} mm > allowed {c.allowed_extension * 1e3:.1f} mm")
            lines.append(f"  {label(d)}, joint {c.joint}: " + "; ".join(why))
    else:
        c = designs[0].checks
        lines.append("spring checks passed: spring length "
                     f"{min(x.length_min for x in c) * 1e3:.1f}..{max(x.length_max for x in c) * 1e3:.1f} mm over the "
                     f"range, unloaded {c[0].unloaded_length * 1e3:.1f} mm, largest extension "
                     f"{max(x.max_extension for x in c) * 1e3:.1f} mm")
    return "\n".join(lines)


def plot(designs, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n_seg = len(designs[0].segments)
    fig, axes = plt.subplots(len(designs), n_seg, figsize=(5 * n_seg, 2.6 * len(designs)), squeeze=False,
                             sharex=True)
    for r, d in enumerate(designs):
        for s, seg in enumerate(d.segments):
            ax = axes[r, s]
            for x, (cable, T) in enumerate(d.tensions.items()):
                for j in seg.joints:
                    ax.plot(d.sigma, T[:, j - 1], ls="-" if x == 0 else "--", color=f"C{j - seg.joints[0]}",
                            label=f"joint {j}" + ("" if cable == "T" else f", cable {cable}"))
            ax.axhline(0.0, color="0.6", lw=0.8)
            ax.set_title(f"{label(d)}: segment {seg.segment} ({d.sweep} sweep)", fontsize=9)
            ax.set_ylabel("tension, N")
            if r == len(designs) - 1:
                ax.set_xlabel("sweep parameter")
            ax.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def check_plot_path(path):
    """:raises InputError: for a figure file that could not be written."""
    if path is None:
        return
    from matplotlib.backend_bases import FigureCanvasBase

    ext = os.path.splitext(path)[1].lstrip(".").lower()
    formats = FigureCanvasBase.get_supported_filetypes()
    if ext not in formats:
        raise InputError(f"--plot {path}: unknown figure format {'.' + ext if ext else '(no extension)'}; "
                         f"use one of {', '.join('.' + f for f in sorted(formats))}")
    folder = os.path.dirname(os.path.abspath(path))
    if os.path.isdir(path):
        raise InputError(f"--plot {path}: is a folder; name a file")
    if not os.path.isdir(folder):
        raise InputError(f"--plot {path}: the folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise InputError(f"--plot {path}: cannot write in {folder}")


def main(argv=None):
    args = build_parser().parse_args(argv)
    with small_solves(args.blas_threads):
        return run_to_closed_pipe(_main, args)


def _main(args):
    try:
        if args.method == "zero" and args.constraint is not None:
            raise InputError(f"--{args.constraint}: the zero method solves in closed form, with no bounds to "
                             "apply or lift")
        params = load_parameters(args.params) if args.params else _core.Parameters()
        weights = parse_weights(args.weights, params.n_segments)
        if args.allowed_extension is not None and not args.allowed_extension > 0:
            raise InputError("--allowed-extension: expected a length > 0 (m)")
        check_plot_path(args.plot)
        if args.plot:
            from usrt import plots

            plots.require_matplotlib("--plot")
    except (InputError, ValueError) as e:
        print(f"usrt-springs: error: {e}", file=sys.stderr)
        return 2
    designs = []
    for method, constrained in runs(args.method, args.constraint):
        w = weights[:, :1] if method == "vertical" else weights
        name = f"{method} ({'k>=0' if constrained else 'free'})" if method != "zero" else method
        try:
            d = design(params, method, constrained, w, args.points, args.rule, args.allowed_extension)
        except SpringDesignError as e:
            print(f"usrt-springs: {name}: {e}", file=sys.stderr)
            return 1
        except ValueError as e:
            print(f"usrt-springs: error: {e}", file=sys.stderr)
            return 2
        if not np.isfinite(d.k).all():
            bad = [i + 1 for i in np.nonzero(~np.isfinite(d.k))[0]]
            print(f"usrt-springs: {name}: no finite stiffness for joints {', '.join(map(str, bad))} with these "
                  f"parameters (g = {params.g:g} m/s^2: without gravity or spring pretension there is no load for "
                  f"the springs to carry)", file=sys.stderr)
            return 1
        designs.append(d)
    if args.plot:
        plot(designs, args.plot)
    if args.json:
        print(json.dumps({"n_links": params.n_links, "quadrature": {"points": args.points, "rule": args.rule},
                          "designs": [d.as_dict() for d in designs]}, indent=2))
    else:
        print(table(designs, params.n_links, weights))
    failing = [d for d in designs if not all(c.passes for c in d.checks)]
    if failing:
        print(f"usrt-springs: spring checks failed for {', '.join(label(d) for d in failing)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
