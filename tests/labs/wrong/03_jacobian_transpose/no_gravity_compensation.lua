-- expect-score: 8
-- expect-failed: regulation with gravity compensation
-- expect-failed: regulation elsewhere, anisotropic stiffness
-- expect-failed: calm near full reach
-- Mistake: gravity compensation is never added, whatever ctx.gains.gravity_compensation says.
-- Why these checks: the arm sags in every run in gravity with compensation on (regulation, the
--  line out of reach); the singular-pose runs lie on a table and the sag run has compensation off
--  anyway.
local M = {}

function M.jacobian(q, l1, l2)
  local s1, c1 = math.sin(q[1]), math.cos(q[1])
  local s12, c12 = math.sin(q[1] + q[2]), math.cos(q[1] + q[2])
  return mat{ { -l1 * s1 - l2 * s12, -l2 * s12 }, { l1 * c1 + l2 * c12, l2 * c12 } }
end

function M.jacobian_transpose(ctx)
  local gains = ctx.gains
  local F = gains.stiffness:cmul(ctx.x_d - ctx.x) - gains.damping:cmul(ctx.xdot)
  return ctx.J:transpose() * F - gains.joint_damping:cmul(ctx.qd)
end

return M
