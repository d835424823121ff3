-- expect-score: 3
-- expect-failed: exact model: each joint follows its closed form
-- expect-failed: exact model: closed form from another pose with other gains
-- expect-failed: wrong model: steady-state error Kp^-1 M_hat^-1 (g - g_hat)
-- expect-failed: wrong model elsewhere: steady-state error as predicted
-- Mistake: the gains are hard-coded (Kp = 100, Kv = 20 on both joints) instead of read from ctx.gains.
-- Why these checks: Kp = 100, Kv = 20 on both joints differs from the visible and hidden gains:
--  the closed forms and the predicted steady-state errors (which scale with Kp^-1) fail; tracking
--  with an exact model is good with any decent gains.
local M = {}

function M.computed_torque(ctx)
  local kp, kv = ctx.gains.kp, ctx.gains.kv
  local e, ed = ctx.q_d - ctx.q, ctx.qd_d - ctx.qd
  local f_servo = ctx.qdd_d + ed * 20 + e * 100
  return ctx.M * f_servo + ctx.Cqd + ctx.g
end

return M
