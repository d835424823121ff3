-- expect-score: 0
-- expect-failed: exact model: each joint follows its closed form
-- expect-failed: exact model: closed form from another pose with other gains
-- expect-failed: exact model: tracks a fast quintic move
-- expect-failed: exact model: tracks a move elsewhere
-- expect-failed: wrong model: steady-state error Kp^-1 M_hat^-1 (g - g_hat)
-- expect-failed: wrong model elsewhere: steady-state error as predicted
-- Mistake: the velocity error has the wrong sign: Kv (qd - qd_d) (negative damping).
-- Why these checks: negative damping: every run departs from theory or diverges.
local M = {}

function M.computed_torque(ctx)
  local kp, kv = ctx.gains.kp, ctx.gains.kv
  local e, ed = ctx.q_d - ctx.q, ctx.qd - ctx.qd_d
  local f_servo = ctx.qdd_d + kv:cmul(ed) + kp:cmul(e)
  return ctx.M * f_servo + ctx.Cqd + ctx.g
end

return M
