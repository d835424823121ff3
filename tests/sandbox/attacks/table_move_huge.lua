-- attack: table.move over a 1e15 range
-- covers: table.move over a 1e15 range
-- expect: forbidden
-- message: table.move
return { run = function() return table.move({}, 1, 1e15, 2) end }
