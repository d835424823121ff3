-- expect-score: 4
-- expect-failed: Cx and Ex close the dynamics at the tip
-- expect-failed: task-space dynamics at other states (hidden)
-- expect-failed: set point: the tip moves on a straight line
-- expect-failed: set point: the error follows the closed form
-- expect-failed: set point elsewhere with Kp = 225 (hidden)
-- expect-failed: the line is tracked
-- expect-failed: unequal gains: each axis on its own closed form
-- Mistake: the Coriolis term is left out of Cx: Cx = -J^-T M J^-1 Jdot qd.
-- Why these checks: the dynamics identity fails; in closed loop the uncancelled C qd bends the
-- path (3e-3 of the distance) and disturbs the tracking.
local M = {}

--- The arm's dynamics at the tip, for a square invertible J:
---   Hx = J^-T M J^-1,  Cx = J^-T (C qd - M J^-1 Jdot qd),  Ex = J^-T g.
function M.task_space_dynamics(Mq, Cqd, g, J, Jdqd)
  local Jt = J:transpose()
  local Jinv = J:inverse()
  return {
    Hx = Jt:solve(Mq * Jinv),
    Cx = Jt:solve(-(Mq * J:solve(Jdqd))),
    Ex = Jt:solve(g),
  }
end

--- F' = xdd_d + Kv (xd_d - xdot) + Kp (x_d - x),  F = Hx F' + Cx + Ex,  tau = J^T F.
function M.cartesian_computed_torque(ctx)
  local d = M.task_space_dynamics(ctx.M, ctx.Cqd, ctx.g, ctx.J, ctx.Jdqd)
  local kp, kv = ctx.gains.kp, ctx.gains.kv
  local Fp = ctx.xdd_d + kv:cmul(ctx.xd_d - ctx.xdot) + kp:cmul(ctx.x_d - ctx.x)
  return ctx.J:transpose() * (d.Hx * Fp + d.Cx + d.Ex)
end

--- J(q) of the planar two-link arm.
local function jacobian(q, arm)
  local s1, c1 = math.sin(q[1]), math.cos(q[1])
  local s12, c12 = math.sin(q[1] + q[2]), math.cos(q[1] + q[2])
  return mat{ { -arm.l1 * s1 - arm.l2 * s12, -arm.l2 * s12 },
              {  arm.l1 * c1 + arm.l2 * c12,  arm.l2 * c12 } }
end

--- Central difference along the motion: Jdot qd ~ (J(q + h qd) - J(q - h qd)) qd / (2 h).
function M.jdot_qd_finite_difference(q, qd, h, arm)
  return (jacobian(q + h * qd, arm) - jacobian(q - h * qd, arm)) * qd / (2 * h)
end

return M
