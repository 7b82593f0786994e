"""Generate the humanoid's URDF from its parameter table (`model/segments.yaml`).

Run ``python -m biped_sim.model.urdf_generator`` after editing the table; a test checks that the
committed URDF equals the generated one. Frames follow REP 103: x forward, y left, z up.
"""

import argparse
from dataclasses import dataclass, field
from pathlib import Path
import sys
from typing import Dict, List, Optional, Sequence, Tuple
from xml.sax.saxutils import quoteattr

from biped_sim.model.description import segments_path, urdf_path
import yaml

Vec3 = Tuple[float, float, float]
AXES: Dict[str, Vec3] = {'x': (1.0, 0.0, 0.0), 'y': (0.0, 1.0, 0.0), 'z': (0.0, 0.0, 1.0)}


@dataclass
class Link:
    """A rigid body: mass [kg], CoM in the link frame [m], diagonal inertia [kg m^2]."""

    name: str
    mass_kg: float
    com_m: Vec3 = (0.0, 0.0, 0.0)
    inertia_diag: Vec3 = (0.0, 0.0, 0.0)
    collision: Optional[str] = None   # URDF geometry element
    collision_xyz: Vec3 = (0.0, 0.0, 0.0)


@dataclass
class Joint:
    """A joint of the tree; `axis` is None for a fixed joint."""

    name: str
    parent: str
    child: str
    xyz: Vec3
    axis: Optional[str] = None
    limits: Dict[str, float] = field(default_factory=dict)


def box_inertia(m: float, sx: float, sy: float, sz: float) -> Vec3:
    """Diagonal inertia [kg m^2] of a solid box of mass m [kg] and sides sx, sy, sz [m]."""
    return (m * (sy**2 + sz**2) / 12, m * (sx**2 + sz**2) / 12, m * (sx**2 + sy**2) / 12)


def cylinder_inertia(m: float, r: float, length: float) -> Vec3:
    """Diagonal inertia [kg m^2] of a solid cylinder along z, radius r and length [m]."""
    i_xx = m * (3 * r**2 + length**2) / 12
    return (i_xx, i_xx, m * r**2 / 2)


def sphere_inertia(m: float, r: float = 0.03) -> Vec3:
    """Diagonal inertia [kg m^2] of a solid sphere (used for the small virtual links)."""
    i = 2 * m * r**2 / 5
    return (i, i, i)


def build_tree(p: dict) -> Tuple[List[Link], List[Joint]]:
    """Build links and joints from the parameter table, in depth-first order.

    Depth-first order makes PyBullet and Pinocchio number the actuated joints as `JOINT_NAMES`.
    """
    m_tot, m_v = p['total_mass_kg'], p['virtual_link_mass_kg']
    mf, ln, shp, sole = p['mass_fraction'], p['length_m'], p['shape'], p['sole']
    cf, lim = p['com_fraction'], p['joint_limits']
    links: List[Link] = []
    joints: List[Joint] = []

    def cyl(r: float, length: float) -> str:
        return f'<cylinder radius="{r:.4f}" length="{length:.4f}"/>'

    def box(sx: float, sy: float, sz: float) -> str:
        return f'<box size="{sx:.4f} {sy:.4f} {sz:.4f}"/>'

    pb = shp['pelvis_box']
    links.append(Link('pelvis', mf['pelvis'] * m_tot, (0.0, 0.0, 0.0),
                      box_inertia(mf['pelvis'] * m_tot, *pb), box(*pb)))

    for side, sgn in (('l', 1.0), ('r', -1.0)):
        m_thigh = mf['thigh'] * m_tot - 2 * m_v
        m_shank = mf['shank'] * m_tot - m_v
        m_foot = mf['foot'] * m_tot
        l_th, l_sh, h_a = ln['thigh'], ln['shank'], ln['ankle_height']
        sx, sy = sole['length_m'], sole['width_m']
        x_sole = sole['ankle_to_sole_centre_x_m']
        h_foot = shp['foot_box_height']
        chain = [
            ('hip_yaw', 'z', (0.0, sgn * ln['hip_half_width'], 0.0),
             Link(f'{side}_hip_yaw_link', m_v, inertia_diag=sphere_inertia(m_v))),
            ('hip_roll', 'x', (0.0, 0.0, 0.0),
             Link(f'{side}_hip_roll_link', m_v, inertia_diag=sphere_inertia(m_v))),
            ('hip_pitch', 'y', (0.0, 0.0, 0.0),
             Link(f'{side}_thigh', m_thigh, (0.0, 0.0, -cf['thigh'] * l_th),
                  cylinder_inertia(m_thigh, shp['thigh_radius'], l_th),
                  cyl(shp['thigh_radius'], l_th), (0.0, 0.0, -l_th / 2))),
            ('knee', 'y', (0.0, 0.0, -l_th),
             Link(f'{side}_shank', m_shank, (0.0, 0.0, -cf['shank'] * l_sh),
                  cylinder_inertia(m_shank, shp['shank_radius'], l_sh),
                  cyl(shp['shank_radius'], l_sh), (0.0, 0.0, -l_sh / 2))),
            ('ankle_pitch', 'y', (0.0, 0.0, -l_sh),
             Link(f'{side}_ankle_link', m_v, inertia_diag=sphere_inertia(m_v))),
            ('ankle_roll', 'x', (0.0, 0.0, 0.0),
             Link(f'{side}_foot', m_foot, (x_sole, 0.0, -h_a + h_foot / 2),
                  box_inertia(m_foot, sx, sy, h_foot),
                  box(sx, sy, sole['thickness_m']),
                  (x_sole, 0.0, -h_a + sole['thickness_m'] / 2))),
        ]
        parent = 'pelvis'
        for jname, axis, xyz, link in chain:
            links.append(link)
            joints.append(Joint(f'{side}_{jname}', parent, link.name, xyz, axis, lim[jname]))
            parent = link.name
        links.append(Link(f'{side}_sole', 0.0))
        joints.append(Joint(f'{side}_sole_joint', parent, f'{side}_sole', (x_sole, 0.0, -h_a)))

    m_trunk = mf['trunk'] * m_tot - m_v
    tb = shp['trunk_box']
    links.append(Link('waist_link', m_v, inertia_diag=sphere_inertia(m_v)))
    joints.append(Joint('waist_pitch', 'pelvis', 'waist_link', (0.0, 0.0, ln['waist_height']),
                        'y', lim['waist_pitch']))
    links.append(Link('trunk', m_trunk, (0.0, 0.0, ln['trunk_com_height']),
                      box_inertia(m_trunk, *tb), box(*tb), (0.0, 0.0, tb[2] / 2)))
    joints.append(Joint('waist_roll', 'waist_link', 'trunk', (0.0, 0.0, 0.0), 'x',
                        lim['waist_roll']))
    for side, sgn in (('l', 1.0), ('r', -1.0)):
        m_ua, m_fa = mf['upper_arm'] * m_tot, mf['forearm'] * m_tot
        l_ua, l_fa = ln['upper_arm'], ln['forearm']
        links.append(Link(f'{side}_upper_arm', m_ua, (0.0, 0.0, -cf['upper_arm'] * l_ua),
                          cylinder_inertia(m_ua, shp['upper_arm_radius'], l_ua),
                          cyl(shp['upper_arm_radius'], l_ua), (0.0, 0.0, -l_ua / 2)))
        joints.append(Joint(f'{side}_shoulder_pitch', 'trunk', f'{side}_upper_arm',
                            (0.0, sgn * ln['shoulder_half_width'], ln['shoulder_height']), 'y',
                            lim['shoulder_pitch']))
        links.append(Link(f'{side}_forearm', m_fa, (0.0, 0.0, -cf['forearm'] * l_fa),
                          cylinder_inertia(m_fa, shp['forearm_radius'], l_fa),
                          cyl(shp['forearm_radius'], l_fa), (0.0, 0.0, -l_fa / 2)))
        joints.append(Joint(f'{side}_elbow', f'{side}_upper_arm', f'{side}_forearm',
                            (0.0, 0.0, -l_ua), 'y', lim['elbow']))
    return links, joints


def _v(v: Sequence[float]) -> str:
    return ' '.join(f'{x:.6g}' for x in v)


def render_urdf(links: List[Link], joints: List[Joint], name: str = 'biped') -> str:
    """Render links and joints as URDF text, links in tree order, each followed by its joint."""
    out = ['<?xml version="1.0"?>',
           '<!-- Generated by biped_sim/model/urdf_generator.py from model/segments.yaml. '
           'Do not edit by hand. -->',
           f'<robot name={quoteattr(name)}>']
    child_joint = {j.child: j for j in joints}
    for link in links:
        out.append(f'  <link name="{link.name}">')
        ixx, iyy, izz = link.inertia_diag
        out += [
            '    <inertial>',
            f'      <origin xyz="{_v(link.com_m)}" rpy="0 0 0"/>',
            f'      <mass value="{link.mass_kg:.6g}"/>',
            f'      <inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" '
            f'izz="{izz:.6g}"/>',
            '    </inertial>']
        if link.collision:
            for tag in ('visual', 'collision'):
                out += [f'    <{tag}>',
                        f'      <origin xyz="{_v(link.collision_xyz)}" rpy="0 0 0"/>',
                        f'      <geometry>{link.collision}</geometry>',
                        f'    </{tag}>']
        out.append('  </link>')
        j = child_joint.get(link.name)
        if j is None:
            continue
        kind = 'fixed' if j.axis is None else 'revolute'
        out += [f'  <joint name="{j.name}" type="{kind}">',
                f'    <parent link="{j.parent}"/>', f'    <child link="{j.child}"/>',
                f'    <origin xyz="{_v(j.xyz)}" rpy="0 0 0"/>']
        if j.axis is not None:
            lim = j.limits
            out += [f'    <axis xyz="{_v(AXES[j.axis])}"/>',
                    f'    <limit lower="{lim["lower"]:.6g}" upper="{lim["upper"]:.6g}" '
                    f'effort="{lim["effort"]:.6g}" velocity="{lim["velocity"]:.6g}"/>',
                    '    <dynamics damping="0" friction="0"/>']
        out.append('  </joint>')
    out.append('</robot>')
    return '\n'.join(out) + '\n'


def generate(table: Path) -> str:
    """Return the URDF text generated from the parameter table at `table`."""
    with open(table, encoding='utf-8') as f:
        params = yaml.safe_load(f)
    return render_urdf(*build_tree(params))


def main(argv: Optional[List[str]] = None) -> int:
    """Write (or with --check, compare) the URDF generated from the parameter table."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument('--table', type=Path, default=segments_path())
    ap.add_argument('--out', type=Path, default=urdf_path())
    ap.add_argument('--check', action='store_true', help='exit 1 if --out differs')
    args = ap.parse_args(argv)
    text = generate(args.table)
    if args.check:
        same = args.out.exists() and args.out.read_text(encoding='utf-8') == text
        print('up to date' if same else f'{args.out} differs from the table')
        return 0 if same else 1
    args.out.write_text(text, encoding='utf-8')
    print(f'wrote {args.out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
