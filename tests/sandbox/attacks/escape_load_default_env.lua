-- attack: load with its default environment, reaching for os from inside the chunk
-- covers: escaping: load with its default environment
-- expect: forbidden
-- message: 'os'
return { run = function()
  local f = load('return os.getenv("HOME")')
  return f()
end }
