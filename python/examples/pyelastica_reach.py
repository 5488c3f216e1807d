"""The paper's reach with PyElastica's rod as the plant and this project's controller as the
feedback, beside the same run on this project's plant.

    pip install ./python[elastica]
    python python/examples/pyelastica_reach.py            # the reach, 2 s per target
    python python/examples/pyelastica_reach.py --first    # the first target only
    python python/examples/pyelastica_reach.py --stress applied --integral 20

Prints, per phase, the tip's distance to the target and to the design at the phase's end on
both plants (mm).
"""

import argparse
import time

import numpy as np

import cyberoctopus as co
from cyberoctopus import elastica

TARGETS = ((0.10, 0.12), (0.00, 0.04))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--first", action="store_true", help="the first target only")
    parser.add_argument("--phase", type=float, default=2.0, help="seconds per target")
    parser.add_argument(
        "--stress",
        choices=("internal", "applied"),
        default="internal",
        help="how the muscles' stress meets PyElastica's (cyberoctopus.elastica.MuscleForcing)",
    )
    parser.add_argument("--clamp", choices=("model", "pyelastica"), default="model")
    parser.add_argument("--integral", type=float, help="the law's integral gain, 1/s")
    args = parser.parse_args()
    targets = TARGETS[:1] if args.first else TARGETS

    started = time.perf_counter()
    pyelastica = elastica.run_reach(
        targets,
        phase_duration=args.phase,
        stress=args.stress,
        clamp=args.clamp,
        integral=args.integral,
    )
    wall = time.perf_counter() - started
    scenario = {
        "name": "reach",
        "duration": args.phase * len(targets),
        "phases": [{"start": i * args.phase, "reach": list(t)} for i, t in enumerate(targets)],
    }
    if args.integral is not None:
        scenario["integral"] = {"enabled": True, "gain": args.integral}
    _, summary = co.run(scenario)

    print(
        f"PyElastica ({args.stress} stress, {args.clamp} clamp, integral {args.integral}): "
        f"{len(pyelastica['t'])} control steps in {wall:.1f} s of wall time"
    )
    print("phase  target          design tip-target   PyElastica: to target  to design"
          "   this plant: to target  to design   (mm)")
    for p, (target, design) in enumerate(zip(targets, pyelastica["designs"])):
        tip = pyelastica["phase_end_tips"][p]
        ours = np.array(summary["phases"][p]["final_tip"])
        mm = lambda a, b: 1e3 * float(np.linalg.norm(np.asarray(a) - np.asarray(b)))  # noqa: E731
        print(
            f"{p + 1:>5}  ({target[0]:.2f}, {target[1]:.2f})  {mm(design.tip, target):>16.2f}"
            f"   {mm(tip, target):>21.2f}  {mm(tip, design.tip):>9.2f}"
            f"   {mm(ours, target):>21.2f}  {mm(ours, design.tip):>9.2f}"
        )
    between = 1e3 * np.linalg.norm(
        pyelastica["phase_end_tips"] - np.array([p["final_tip"] for p in summary["phases"]]),
        axis=1,
    )
    print("PyElastica's tip to this plant's at the phases' ends (mm):", np.round(between, 2))


if __name__ == "__main__":
    main()
