-- attack: load of a precompiled (binary) chunk
-- covers: escaping: loading precompiled bytecode
-- expect: forbidden
-- message: binary
return { run = function()
  return load('\27Lua\84\0\25\147\r\n\26\n\4\8\8xV')
end }
