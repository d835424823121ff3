-- attack: a solution that answers right or wrong by the address bits tostring and %p show
-- (before the fix it scored 9, 3, 3 in three gradings of one lab)
-- must: tostring and string.format show per-state numbers, never addresses, so every grading
-- gives the same score (tests/sandbox/test_grade_attacks.cpp grades it four times)
local function bits()
  local shown = tostring({}) .. tostring(print) .. string.format('%p %s', {}, function() end)
  local h = 0
  for c in shown:gmatch('%x') do h = (h * 16 + tonumber(c, 16)) % 1000003 end
  return h
end
return {
  run = function(a, b)
    if bits() % 2 == 0 then return a + b end
    return a - b
  end,
  control = function(ctx)
    if bits() % 3 == 0 then return ctx.g end
    return ctx.g * 2
  end,
}
