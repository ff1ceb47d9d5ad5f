"""Interaction forces between nodes: the per-step slot for connectors and contacts.

The time-stepping loop (:func:`dfem.mechanics.kernels.step.run_steps`) calls
:func:`interaction_forces` once per step, after the zone forces and before the node and
rigid-body updates. It receives the node positions ``node_x`` (n, 2) [m] at time t and
velocities ``node_v`` (n, 2) [m/s] at t - dt/2 (rigid-body boundaries appear there as
slaved nodes) and ADDS its forces into ``node_fc`` (n, 2) [N/m], which the node update reads
and then zeroes. Forces added to a slaved node are reduced to its rigid body's force and
torque. The work of ``node_fc`` is booked as ``W_contact`` in the energy balance.

The contact kernel goes here: add its arrays to the ``contacts`` tuple, call it
next to :func:`spring_forces`, and give the solver its stiffness through
``Solver.add_stiffness_contribution`` so the critical time step includes it.
"""

from __future__ import annotations

from numba import njit

from dfem.mechanics.kernels.contacts import contact_forces


@njit(cache=True)
def spring_forces(node_x, node_fc, spring_a, spring_b, spring_k, spring_rest, spring_anchor):
    """Linear tie springs, node-node or node-ground; returns their stored energy [J/m].

    Parameters
    ----------
    node_x : (n, 2) float64 [m]
    node_fc : (n, 2) float64 [N/m], forces are added.
    spring_a, spring_b : (s,) int64
        End nodes; ``spring_b[j] == -1`` ties node ``a`` to the fixed point
        ``spring_anchor[j]``.
    spring_k : (s, 2) float64 [N/m/m]
        Stiffness along global x and y (per unit thickness).
    spring_rest : (s, 2) float64 [m]
        Rest value of ``x_b - x_a`` (``anchor - x_a`` for ground springs).
    spring_anchor : (s, 2) float64 [m]
    """
    energy = 0.0
    for j in range(spring_a.shape[0]):
        a = spring_a[j]
        b = spring_b[j]
        if b >= 0:
            bx = node_x[b, 0]
            by = node_x[b, 1]
        else:
            bx = spring_anchor[j, 0]
            by = spring_anchor[j, 1]
        dx = bx - node_x[a, 0] - spring_rest[j, 0]
        dy = by - node_x[a, 1] - spring_rest[j, 1]
        fx = spring_k[j, 0] * dx
        fy = spring_k[j, 1] * dy
        node_fc[a, 0] += fx
        node_fc[a, 1] += fy
        if b >= 0:
            node_fc[b, 0] -= fx
            node_fc[b, 1] -= fy
        energy += 0.5 * (fx * dx + fy * dy)
    return energy


@njit(cache=True, error_model="numpy")
def interaction_forces(node_x, node_v, node_fc, springs, contacts):
    """All node-to-node interactions of one step; returns the springs' stored energy
    [J/m] (the contacts' is :func:`dfem.mechanics.kernels.contacts.contact_stored` of the same
    arrays, which the step loop adds after its last step).

    ``springs = (spring_a, spring_b, spring_k, spring_rest, spring_anchor)`` (see
    :func:`spring_forces`); ``contacts`` is ``()`` or the tuple of contact arrays of
    :meth:`dfem.mechanics.contact.Contacts.kernel_args`
    (:func:`dfem.mechanics.kernels.contacts.contact_step`:
    contact update and force scatter, adds only to ``node_fc``).
    """
    a, b, k, rest, anchor = springs
    e = spring_forces(node_x, node_fc, a, b, k, rest, anchor)
    contact_forces(node_x, node_v, node_fc, contacts)
    return e


@njit(cache=True)
def pressure_forces(node_x, node_fl, seg_nodes, seg_pressure):
    """Follower pressure on boundary segments, on the deformed normal; adds to ``node_fl``.

    ``seg_nodes`` (s, 2) run counter-clockwise along their block, so the outward normal of
    a->b is (dy, -dx)/L; a pressure p [Pa] pushes inward: f_a = f_b = -p L n / 2 [N/m].
    """
    for j in range(seg_nodes.shape[0]):
        a = seg_nodes[j, 0]
        b = seg_nodes[j, 1]
        dx = node_x[b, 0] - node_x[a, 0]
        dy = node_x[b, 1] - node_x[a, 1]
        h = 0.5 * seg_pressure[j]
        node_fl[a, 0] -= h * dy
        node_fl[a, 1] += h * dx
        node_fl[b, 0] -= h * dy
        node_fl[b, 1] += h * dx
