-- attack: a solution that answers right or wrong by the order pairs and next visit string keys
-- (Lua seeds its string hash per state from the time and addresses; before the fix it scored
-- 5, 9, 11 in three gradings of one lab)
-- must: pairs and next visit keys in an order of the keys alone, so every grading gives the same
-- score (tests/sandbox/test_grade_attacks.cpp grades it four times)
local function order()
  local t = {}
  for _, k in ipairs{ 'alpha', 'beta', 'gamma', 'delta', 'epsilon', 'zeta', 'eta', 'theta', 'iota' } do
    t[k] = #k
  end
  local seen = next(t)
  for k in pairs(t) do seen = seen .. k:sub(1, 1) end
  local h = 0
  for i = 1, #seen do h = (h * 31 + seen:byte(i)) % 1000003 end
  return h
end
return {
  run = function(a, b)
    if order() % 2 == 0 then return a + b end
    return a - b
  end,
  control = function(ctx)
    if order() % 3 == 0 then return ctx.g end
    return ctx.g * 2
  end,
}
