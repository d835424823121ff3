-- expect-score: 2
-- expect-failed: singular pose: a command along x is ignored
-- expect-failed: singular pose: tau1 = (l1 + l2) Fy, tau2 = l2 Fy
-- expect-failed: singular pose: other target and stiffness
-- expect-failed: regulation with gravity compensation
-- expect-failed: regulation elsewhere, anisotropic stiffness
-- expect-failed: no compensation: sag K^-1 J^-T g
-- expect-failed: calm near full reach
-- Mistake: the spring pushes away from the target: F = K (x - x_d) - D xdot.
-- Why these checks: the spring pushes the hand away: torques have the wrong sign and every run
--  drifts off; at q = (0, 0) a command along x still gives zero torque, but the bent-elbow run
--  walks away from the target; jacobian() is right.
local M = {}

function M.jacobian(q, l1, l2)
  local s1, c1 = math.sin(q[1]), math.cos(q[1])
  local s12, c12 = math.sin(q[1] + q[2]), math.cos(q[1] + q[2])
  return mat{ { -l1 * s1 - l2 * s12, -l2 * s12 }, { l1 * c1 + l2 * c12, l2 * c12 } }
end

function M.jacobian_transpose(ctx)
  local gains = ctx.gains
  local F = gains.stiffness:cmul(ctx.x - ctx.x_d) - gains.damping:cmul(ctx.xdot)
  local tau = ctx.J:transpose() * F - gains.joint_damping:cmul(ctx.qd)
  if gains.gravity_compensation then tau = tau + ctx.g end
  return tau
end

return M
