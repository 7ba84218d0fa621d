"""Figures of the docs, drawn from the package's own geometry.

    python -m cdpr_fk_ros.figures --out docs

writes ``pulley_geometry.png``: one cable over its swivel pulley
(:mod:`cdpr_fk_ros.pulley`), drawn from :func:`~cdpr_fk_ros.pulley.pulley_span` itself:
in the pulley's plane (the swivel axis a, the normal n towards B), D, the centre M, the
wrap angle beta, the tangent point T and the straight span to B; seen along the axis, the
swivel angle gamma from the reference direction.
"""

import argparse
import math
import os
import sys

import numpy as np

from .pulley import pulley_span, swivel_angle, swivel_references


def pulley_figure(filename, radius=0.3, attachment=(1.6, 0.9, -1.8)):
    """Draw the pulley geometry to ``filename`` (PNG); lengths in arbitrary units."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    axis = (0.0, 0.0, 1.0)
    b = np.array(attachment, dtype=float)
    cable = pulley_span(*b, axis, radius)
    u, span, beta, normal = np.array(cable[1:4]), cable[10], cable[12], np.array(cable[13:16])
    reference = swivel_references([axis])[0]
    gamma = swivel_angle(normal, axis, reference)
    figure, (side, top) = plt.subplots(1, 2, figsize=(10, 4.8))
    _plane_view(side, b, radius, u, span, beta, normal)
    _axis_view(top, b, reference, normal, gamma)
    figure.tight_layout()
    figure.savefig(filename, dpi=110)
    plt.close(figure)
    return filename


def _plane_view(side, b, radius, u, span, beta, normal):
    """Draw, on the axes ``side``, the cable in the pulley's plane: the coordinates along
    the normal n (horizontal) and the axis a (vertical); D, M, T, B, the wrap and the pull."""
    bn, ba = b @ normal, b[2]
    centre = np.array([radius, 0.0])
    tangent = np.array([bn, ba]) - span * np.array([u @ normal, u[2]])
    angles = np.linspace(0.0, 2.0 * math.pi, 200)
    side.plot(centre[0] + radius * np.cos(angles), radius * np.sin(angles), color='0.7')
    arc = np.linspace(0.0, beta, 100)
    side.plot(centre[0] - radius * np.cos(arc), radius * np.sin(arc), lw=3, color='C0',
              label='cable on the pulley (r beta)')
    side.plot([tangent[0], bn], [tangent[1], ba], lw=3, color='C1',
              label='straight span |B - T|')
    side.plot([0.0, 0.0], [-1.2, 0.0], lw=3, color='C0', ls=':',
              label='from the winch, along a')
    side.annotate('', xy=(-0.35, 0.5), xytext=(-0.35, 0.0),
                  arrowprops=dict(arrowstyle='->', color='k'))
    side.text(-0.42, 0.55, 'a')
    side.annotate('', xy=(0.5, -0.7), xytext=(0.0, -0.7),
                  arrowprops=dict(arrowstyle='->', color='k'))
    side.text(0.52, -0.72, 'n')
    for name, (x, y), offset in (('D', (0.0, 0.0), (-0.2, -0.12)),
                                 ('M = D + r n', centre, (-0.15, -0.12)),
                                 ('T', tangent, (0.07, 0.03)), ('B', (bn, ba), (0.06, 0.0))):
        side.plot(x, y, 'ko', ms=4)
        side.text(x + offset[0], y + offset[1], name)
    side.text(centre[0] - 0.3, radius + 0.12, f'beta = {math.degrees(beta):.0f} deg',
              color='C0')
    side.annotate('', xy=(bn - 0.5 * (u @ normal), ba - 0.5 * u[2]), xytext=(bn, ba),
                  arrowprops=dict(arrowstyle='->', color='C3', lw=2))
    side.text(bn - 0.5 * (u @ normal) - 0.5, ba - 0.5 * u[2] + 0.1, 'pull -u', color='C3')
    side.set_xlim(-0.6, bn + 0.3)
    side.set_ylim(ba - 0.2, radius + 0.6)
    side.set_aspect('equal')
    side.set_title("In the pulley's plane (a, n)")
    side.legend(loc='lower left', fontsize=8)
    side.set_xlabel('along n')
    side.set_ylabel('along a')


def _axis_view(top, b, reference, normal, gamma):
    """Draw, on the axes ``top``, the view along the swivel axis: the reference direction,
    the normal n, B and the swivel angle gamma between them."""
    top.plot(0.0, 0.0, 'ko')
    top.text(0.05, -0.15, 'axis a (out of the page)')
    top.annotate('', xy=tuple(reference[:2]), xytext=(0, 0),
                 arrowprops=dict(arrowstyle='->', color='0.5'))
    top.text(reference[0] + 0.03, reference[1] - 0.1, 'reference (base x)', color='0.5')
    top.annotate('', xy=tuple(normal[:2]), xytext=(0, 0),
                 arrowprops=dict(arrowstyle='->', color='k'))
    top.text(normal[0] + 0.03, normal[1], 'n')
    top.plot(b[0] / np.hypot(*b[:2]) * 1.4, b[1] / np.hypot(*b[:2]) * 1.4, 'ko')
    top.text(b[0] / np.hypot(*b[:2]) * 1.4 + 0.05, b[1] / np.hypot(*b[:2]) * 1.4, 'B')
    wedge = np.linspace(0.0, gamma, 50)
    top.plot(0.4 * np.cos(wedge), 0.4 * np.sin(wedge), color='C2')
    top.text(0.45 * math.cos(gamma / 2), 0.45 * math.sin(gamma / 2),
             f'gamma = {math.degrees(gamma):.0f} deg', color='C2')
    top.set_xlim(-0.5, 1.6)
    top.set_ylim(-0.5, 1.3)
    top.set_aspect('equal')
    top.set_title('Along the axis: the swivel angle')


def main(argv=None):
    """Command line; see the module docstring."""
    parser = argparse.ArgumentParser(prog='python -m cdpr_fk_ros.figures',
                                     description=__doc__.split('\n\n')[0])
    parser.add_argument('--out', default='docs', help='output folder')
    args = parser.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    print(pulley_figure(os.path.join(args.out, 'pulley_geometry.png')))
    return 0


if __name__ == '__main__':
    sys.exit(main())
