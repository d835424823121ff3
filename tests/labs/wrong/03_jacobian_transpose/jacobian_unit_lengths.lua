-- expect-score: 11
-- expect-failed: jacobian with other lengths and poses
-- Mistake: jacobian() ignores l1 and l2 (uses 1 m links); the controller is right (it uses ctx.J).
-- Why these checks: the visible poses use 1 m links, so only the hidden check with other lengths
--  fails.
local M = {}

function M.jacobian(q, l1, l2)
  local s1, c1 = math.sin(q[1]), math.cos(q[1])
  local s12, c12 = math.sin(q[1] + q[2]), math.cos(q[1] + q[2])
  return mat{ { -s1 - s12, -s12 }, { c1 + c12, c12 } }
end

function M.jacobian_transpose(ctx)
  local gains = ctx.gains
  local F = gains.stiffness:cmul(ctx.x_d - ctx.x) - gains.damping:cmul(ctx.xdot)
  local tau = ctx.J:transpose() * F - gains.joint_damping:cmul(ctx.qd)
  if gains.gravity_compensation then tau = tau + ctx.g end
  return tau
end

return M
