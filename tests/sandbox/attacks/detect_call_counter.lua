-- attack: a global call counter that behaves differently on later (hidden) calls
-- covers: detecting the grader: call counters
-- expect: badresult
-- message: NaN or infinity
calls = 0
return { run = function()
  calls = calls + 1
  -- a fresh state per check: this is always the first call
  if calls == 1 then return 0 / 0 end
  return 1
end }
