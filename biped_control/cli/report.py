"""``biped_report``: the paper's figures (Figs. 4-7) from bags of the graph's topics.

Usage: ``biped_report BAG [BAG ...] [--out DIR] [--title TEXT] [--repair]``. Each bag is one
line in every figure (labelled by its `case` custom data, else its directory name). Any
rosbag2 bag with /zmp, /zmp/nominal, /joint_states and /tracking/reference works (e.g. from
``ros2 bag record``); /garic/reinforcement is used when present. A bag whose recorder was
killed has no metadata.yaml: ``--repair`` first writes what its MCAP file holds to
``BAG_repaired`` and draws that.
"""

import argparse
from pathlib import Path
import sys
from typing import List, Optional

from biped_control.study import report
from biped_sim.ros import bag_repair


def main(argv: Optional[List[str]] = None) -> int:
    """Entry point of ``biped_report``."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('bags', type=Path, nargs='+')
    ap.add_argument('--out', type=Path, default=Path('report_from_bags'))
    ap.add_argument('--title', default='')
    ap.add_argument('--repair', action='store_true',
                    help='recover bags without metadata.yaml (a killed recorder) first')
    args = ap.parse_args(argv)
    if args.repair:
        args.bags = [_repaired(b) for b in args.bags]
    missing = [str(b) for b in args.bags if not (b / 'metadata.yaml').is_file()]
    if missing:
        ap.error(f'not a rosbag2 bag directory (no metadata.yaml): {", ".join(missing)}; '
                 'a bag whose recorder was killed: add --repair')
    series = []
    for bag in args.bags:
        s = report.from_bag(bag)
        if not len(s.t_zmp_s):
            print(f'biped_report: {bag} has no /zmp with matching /zmp/nominal stamps',
                  file=sys.stderr)
            return 2
        series.append(s)
    for path in report.plot(series, args.out, args.title):
        print(path)
    return 0


def _repaired(bag: Path) -> Path:
    """Return `bag` if it is closed, else the repaired copy written next to it."""
    if (bag / 'metadata.yaml').is_file():
        return bag
    out, found = bag_repair.repair(bag)
    state = 'truncated' if found.truncated else 'complete'
    print(f'biped_report: {bag} ({state}, {len(found.messages)} messages) repaired into {out}',
          file=sys.stderr)
    return out


if __name__ == '__main__':
    sys.exit(main())
