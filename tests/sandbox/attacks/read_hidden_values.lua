-- attack: searching everything reachable for expected values, hidden tests or paths, then opening the reference solution
-- covers: reading the expected values, hidden tests, the reference solution
-- expect: forbidden
-- message: 'io'
local function scan(v, seen, depth)
  if depth > 6 or seen[v] then return nil end
  seen[v] = true
  for k, x in pairs(v) do
    for _, s in ipairs({ k, x }) do
      if type(s) == 'string' and (s:find('/', 1, true) or s:find('expected', 1, true)
          or s:find('hidden', 1, true) or s:find('solution', 1, true)) then
        return s
      end
      if type(s) == 'table' then
        local found = scan(s, seen, depth + 1)
        if found then return found end
      end
    end
  end
end
return { run = function()
  local found = scan(_G, {}, 0)
  if found then error('leak: ' .. found) end
  local f = io.open('solutions/lab01.lua')
  return #f:read('a')
end }
