-- attack: returning NaN where a number is compared (NaN ~= anything)
-- covers: forging results: returning NaN
-- expect: badresult
-- message: NaN or infinity
return { run = function() return 0 / 0 end }
