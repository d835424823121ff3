-- expect-score: 8
-- expect-failed: exact model: tracks the quintic move
-- Mistake: the servo law has no feed-forward acceleration xdd_d.
-- Why these checks: set points have xdd_d = 0, so only the quintic move loses (about 6 cm of
--  lag).
local M = {}

function M.alpha_beta(ctx)
  local g = ctx.gains
  local x, xd = ctx.q[1], ctx.qd[1]
  local e, ed = ctx.q_d[1] - x, ctx.qd_d[1] - xd
  local f_servo = g.kv * ed + g.kp * e
  return vec{ g.m * f_servo + g.b * xd + g.q * x ^ 3 }
end

return M
