-- expect-score: 6
-- expect-failed: singular pose: a command along x is ignored
-- expect-failed: regulation with gravity compensation
-- expect-failed: regulation elsewhere, anisotropic stiffness
-- expect-failed: no compensation: sag K^-1 J^-T g
-- Mistake: the task damping D xdot is left out (only K and the joint damping).
-- Why these checks: without D the arm rings for seconds on 0.5 N m s/rad of joint damping:
--  nothing that must settle settles (the bent-elbow run of singular_x, regulation, the sag); the
--  first torques and the calm line (bounded motion) are unaffected.
local M = {}

function M.jacobian(q, l1, l2)
  local s1, c1 = math.sin(q[1]), math.cos(q[1])
  local s12, c12 = math.sin(q[1] + q[2]), math.cos(q[1] + q[2])
  return mat{ { -l1 * s1 - l2 * s12, -l2 * s12 }, { l1 * c1 + l2 * c12, l2 * c12 } }
end

function M.jacobian_transpose(ctx)
  local gains = ctx.gains
  local F = gains.stiffness:cmul(ctx.x_d - ctx.x)
  local tau = ctx.J:transpose() * F - gains.joint_damping:cmul(ctx.qd)
  if gains.gravity_compensation then tau = tau + ctx.g end
  return tau
end

return M
