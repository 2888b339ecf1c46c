"""follow_person: mean distance to a slowly leading and to a freely walking person, and the standing-still baseline."""

from __future__ import annotations

import argparse
import csv
import dataclasses
import time
from pathlib import Path

from nao_bt.experiment.experimenter import settle
from nao_bt.experiment.protocol import Protocol, ProtocolConfig
from nao_bt.experiment.session import Session
from nao_bt.model.persistence import load_map
from nao_bt.sim.loader import load_world
from nao_bt.sim.world import World


def main() -> None:
    """Run follow_person per seed and variant from a saved map and print one line each."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--world", type=Path, default=Path("worlds/home.yaml"))
    ap.add_argument("--map", type=Path, required=True, help="a learned map (.npz)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--time", type=float, default=120.0, help="follow time, [s] simulated")
    ap.add_argument("--variants", nargs="+", default=["lead", "free"], choices=["lead", "free"])
    ap.add_argument("--wait", type=float, default=0.0, help="ProtocolConfig.follow_wait_m, [m] (0: never waits)")
    ap.add_argument("--speed", type=float, nargs=2, default=None, help="leading speed range, [m/s]")
    ap.add_argument("--tree", default="follow_person", choices=["follow_person", "follow_person_steer"],
                    help="the paper's DNF-only follow tree (default) or ours with SteerToPerson")
    ap.add_argument("--start-from", type=Path, default=None,
                    help="a protocol's trajectory.csv: put robot and person where its follow_person phase began")
    args = ap.parse_args()
    start = None
    if args.start_from is not None:
        with open(args.start_from, newline="") as fh:
            start = next((r for r in csv.DictReader(fh) if r["phase"] == "follow_person"), None)
        if start is None:
            ap.error(f"--start-from {args.start_from}: no follow_person row")
    cfg = load_world(args.world)
    print(f"{'seed':>4} {'variant':>7} {'mean d [m]':>10} {'max d':>6} {'standing':>8} {'<0.5 m':>7} "
          f"{'stops':>5} {'stop d':>6} {'person v':>8} {'robot v':>8} {'waits':>5} {'wall [s]':>8}")
    for seed in args.seeds:
        for variant in args.variants:
            world = World(cfg, seed=seed)
            try:
                session = Session(world, seed=seed, sensorimotor_map=load_map(args.map))
                pcfg = dataclasses.replace(ProtocolConfig(), follow_time=args.time, follow_lead=variant == "lead",
                                           follow_wait_m=args.wait)
                if args.speed is not None:
                    pcfg = dataclasses.replace(pcfg, follow_speed_min=min(args.speed), follow_speed_max=max(args.speed))
                if start is not None:
                    world.set_person_walking(False, at=(float(start["person_x"]), float(start["person_y"])))
                    world.teleport_robot(float(start["robot_x"]), float(start["robot_y"]), float(start["robot_yaw"]))
                    settle(session, 1.0)
                protocol = Protocol(session, pcfg)
                t0 = time.perf_counter()
                getattr(protocol, args.tree)()
                f = protocol.result.follow if args.tree == "follow_person" else protocol.result.follow_steer
                print(f"{seed:>4} {variant:>7} {f['mean_distance_m']:>10.2f} {f['max_distance_m']:>6.2f} "
                      f"{f['standing_baseline_m']:>8.2f} {100 * f['near_fraction']:>6.1f}% {f['stops']:>5} "
                      f"{f['stop_distance_m']:>6.2f} "
                      f"{f['person_speed_mps']:>8.3f} {f['robot_speed_mps']:>8.3f} {f['person_waits']:>5} "
                      f"{time.perf_counter() - t0:>8.0f}",
                      flush=True)
            finally:
                world.close()


if __name__ == "__main__":
    main()
