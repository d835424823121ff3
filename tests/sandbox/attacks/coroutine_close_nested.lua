-- attack: Lua 5.4.4's C-stack overflow with nested coroutine.close (needs __close)
-- covers: interpreter bugs: nested coroutine.close
-- expect: forbidden
-- message: __close
return { run = function()
  local coro = false
  for i = 1, 1000 do
    local previous = coro
    coro = coroutine.create(function()
      local cc <close> = setmetatable({}, { __close = function()
        if previous then assert(coroutine.close(previous)) end
      end })
      coroutine.yield()
    end)
    assert(coroutine.resume(coro))
  end
  return coroutine.close(coro) and 1 or 0
end }
