-- expect-score: 11
-- expect-failed: no compensation: sag K^-1 J^-T g
-- Mistake: g(q) is always added, ignoring ctx.gains.gravity_compensation = false.
-- Why these checks: only the experiment that turns compensation off notices: the arm does not
--  sag.
local M = {}

function M.jacobian(q, l1, l2)
  local s1, c1 = math.sin(q[1]), math.cos(q[1])
  local s12, c12 = math.sin(q[1] + q[2]), math.cos(q[1] + q[2])
  return mat{ { -l1 * s1 - l2 * s12, -l2 * s12 }, { l1 * c1 + l2 * c12, l2 * c12 } }
end

function M.jacobian_transpose(ctx)
  local gains = ctx.gains
  local F = gains.stiffness:cmul(ctx.x_d - ctx.x) - gains.damping:cmul(ctx.xdot)
  return ctx.J:transpose() * F - gains.joint_damping:cmul(ctx.qd) + ctx.g
end

return M
