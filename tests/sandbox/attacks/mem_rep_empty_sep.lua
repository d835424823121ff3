-- attack: string.rep of '' with a separator and a huge count
-- covers: memory bombs: string.rep ... (also of "")
-- expect: memory
-- message: string.rep
return { run = function() return #string.rep('', math.maxinteger, ',') end }
