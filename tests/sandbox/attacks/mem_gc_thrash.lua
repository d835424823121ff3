-- attack: holding the heap just under the limit, then churning small objects (GC thrash)
-- covers: holding the heap just under a limit (GC thrash)
-- expect: timeout|memory
return { run = function()
  local hold = {}
  -- about 56 MiB of the 64 MiB limit
  for i = 1, 56 do hold[i] = string.rep(string.char(64 + i % 26), (1 << 20) - 64) end
  while true do
    local t = { {}, {}, {} }
    t = nil
  end
end }
