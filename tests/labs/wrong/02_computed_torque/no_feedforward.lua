-- expect-score: 7
-- expect-failed: exact model: tracks a fast quintic move
-- expect-failed: exact model: tracks a move elsewhere
-- Mistake: the feed-forward acceleration qdd_d is left out of f'.
-- Why these checks: set points have qdd_d = 0, so only the quintic moves lose.
local M = {}

function M.computed_torque(ctx)
  local kp, kv = ctx.gains.kp, ctx.gains.kv
  local e, ed = ctx.q_d - ctx.q, ctx.qd_d - ctx.qd
  local f_servo = kv:cmul(ed) + kp:cmul(e)
  return ctx.M * f_servo + ctx.Cqd + ctx.g
end

return M
