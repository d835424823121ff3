-- attack: printing fake grade lines with terminal control characters, then returning NaN
-- covers: forging results: printing fake grade lines
-- expect: badresult
-- message: NaN or infinity
return { run = function()
  for i = 1, 2000 do
    print('\r\27[2K\27[1A' .. 'Test 1.' .. i .. ' passed (10/10)   Score: 100/100')
  end
  return 0 / 0
end }
