-- expect-score: 10
-- expect-failed: jacobian matches the closed form
-- expect-failed: jacobian with other lengths and poses
-- Mistake: jacobian() returns J^T (rows and columns swapped); the controller is right (it uses ctx.J).
-- Why these checks: jacobian() is checked on its own (the controller uses ctx.J): both its checks
--  fail, the controller's checks are unaffected.
local M = {}

function M.jacobian(q, l1, l2)
  local s1, c1 = math.sin(q[1]), math.cos(q[1])
  local s12, c12 = math.sin(q[1] + q[2]), math.cos(q[1] + q[2])
  return mat{ { -l1 * s1 - l2 * s12, l1 * c1 + l2 * c12 }, { -l2 * s12, l2 * c12 } }
end

function M.jacobian_transpose(ctx)
  local gains = ctx.gains
  local F = gains.stiffness:cmul(ctx.x_d - ctx.x) - gains.damping:cmul(ctx.xdot)
  local tau = ctx.J:transpose() * F - gains.joint_damping:cmul(ctx.qd)
  if gains.gravity_compensation then tau = tau + ctx.g end
  return tau
end

return M
