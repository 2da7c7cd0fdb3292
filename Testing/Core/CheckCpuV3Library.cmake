# The x86-64-v3 copy of the CPU code (libpbvr_cpu_v3) is loaded on every x86-64 machine,
# also on those without AVX2, and is only called where the processor has it. So:
#  - it may export nothing but its table: an exported inline function would be bound in
#    place of the baseline copy's by the dynamic linker;
#  - loading it may run none of its code: no initialisers of its own (the one entry of
#    .init_array is the C runtime's, compiled for the baseline) and no IFUNC resolvers.
# cmake -DLIB=... -DNM=... -DREADELF=... -P CheckCpuV3Library.cmake
execute_process(COMMAND "${NM}" -D --defined-only "${LIB}" OUTPUT_VARIABLE exported RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${NM} failed on ${LIB}")
endif()
string(STRIP "${exported}" exported)
if(NOT exported MATCHES "^[0-9a-f]+ [DR] pbvrCpuKernelsV3$")
  message(FATAL_ERROR "${LIB} exports more than its table:\n${exported}")
endif()
execute_process(COMMAND "${READELF}" -W -S --dyn-syms "${LIB}" OUTPUT_VARIABLE elf RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${READELF} failed on ${LIB}")
endif()
if(elf MATCHES "\\.preinit_array|\\.ctors|IFUNC")
  message(FATAL_ERROR "${LIB} has pre-initialisers, constructors or IFUNC symbols")
endif()
# The section line: [Nr] Name Type Address Off Size ...
if(NOT elf MATCHES "\\.init_array +INIT_ARRAY +[0-9a-f]+ +[0-9a-f]+ +([0-9a-f]+)")
  message(FATAL_ERROR "${LIB} has no .init_array (expected the C runtime's one entry)")
endif()
if(NOT CMAKE_MATCH_1 STREQUAL "000008")
  message(FATAL_ERROR "${LIB} has initialisers of its own (.init_array of 0x${CMAKE_MATCH_1} bytes, not 8)")
endif()
message(STATUS "${LIB}: exports ${exported}; one initialiser, the C runtime's")
