# Fails unless README.md quotes SOURCE verbatim: the README's embedding
# example is the program that the test suite builds and runs.
file(READ "${README}" readme)
file(READ "${SOURCE}" source)
string(FIND "${readme}" "${source}" at)
if(at EQUAL -1)
  message(FATAL_ERROR "README.md does not contain ${SOURCE} verbatim: update the README's example")
endif()
