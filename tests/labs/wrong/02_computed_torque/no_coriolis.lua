-- expect-score: 3
-- expect-failed: exact model: each joint follows its closed form
-- expect-failed: exact model: closed form from another pose with other gains
-- expect-failed: exact model: tracks a fast quintic move
-- expect-failed: exact model: tracks a move elsewhere
-- Mistake: the Coriolis and centrifugal torques C(q,qd) qd are left out.
-- Why these checks: C qd matters whenever the arm moves fast (steps and quintics alike), not at
--  rest: the steady-state errors of the wrong model are still right.
local M = {}

function M.computed_torque(ctx)
  local kp, kv = ctx.gains.kp, ctx.gains.kv
  local e, ed = ctx.q_d - ctx.q, ctx.qd_d - ctx.qd
  local f_servo = ctx.qdd_d + kv:cmul(ed) + kp:cmul(e)
  return ctx.M * f_servo + ctx.g
end

return M
