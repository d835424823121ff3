-- expect-score: 6
-- expect-failed: regulation with the plain inverse
-- expect-failed: regulation elsewhere
-- expect-failed: plain inverse: tracks, then blows up at the edge
-- Mistake: the controller maps the Cartesian errors with J^T where J^-1 (J*) belongs.
-- Why these checks: J^T with joint gains is a (weak) Jacobian transpose controller: it does not
--  follow the reference's regulation path and never blows up at the edge, but it is calm and
--  stops stretched out, so the damped checks pass; damped_inverse itself is right.
local M = {}

function M.damped_inverse(J, lambda)
  local rows = J:size()
  local Jt = J:transpose()
  return Jt * (J * Jt + mat.identity(rows) * lambda ^ 2):inverse()
end

function M.inverse_jacobian(ctx)
  local gains = ctx.gains
  local Jinv = ctx.J:transpose()
  return gains.kp:cmul(Jinv * (ctx.x_d - ctx.x)) + gains.kv:cmul(Jinv * (ctx.xd_d - ctx.xdot))
       - gains.joint_damping:cmul(ctx.qd) + ctx.g
end

return M
