# cmake -DFILE=<gen>/uvms.cxx -P UvmsIdlRegisterOnce.cmake
#
# fastddsgen 2.3 with -typeobject puts `registeruvmsTypes();` into the default constructor
# of every IDL struct. That function re-adds the TypeObject of every type of uvms.idl each
# time (string allocations and map look-ups in Fast DDS's TypeObjectFactory): tens of
# microseconds and ~600 heap allocations per service step, the largest CPU cost of the
# distributed loop (docs/performance.md, "Where the step time goes"), and a data race,
# since the factory is not safe against concurrent use (services/common/src/participant.cpp)
# while samples are constructed in listener threads. The registration itself is needed
# once per process; this rewrites the constructors to call it through one function-local
# static (thread-safe, once), which changes nothing else in the generated code.
if(NOT FILE)
  message(FATAL_ERROR "UvmsIdlRegisterOnce: FILE not set")
endif()
file(READ "${FILE}" text)
string(FIND "${text}" "uvms_register_types_once" done)
if(NOT done EQUAL -1)
  return()  # already rewritten
endif()
set(call "    registeruvmsTypes();")
string(FIND "${text}" "${call}" at)
if(at EQUAL -1)
  message(WARNING "UvmsIdlRegisterOnce: no '${call}' in ${FILE} (fastddsgen changed?): left as is")
  return()
endif()
set(include_line "#include \"uvmsTypeObject.h\"")
string(FIND "${text}" "${include_line}" inc)
if(inc EQUAL -1)
  message(FATAL_ERROR "UvmsIdlRegisterOnce: ${FILE} does not include uvmsTypeObject.h")
endif()
string(REPLACE "${call}" "    uvms_register_types_once();" text "${text}")
string(REPLACE "${include_line}" "${include_line}
// Added by cmake/UvmsIdlRegisterOnce.cmake: register the TypeObjects once per process.
static void uvms_register_types_once()
{
    static const bool registered = (registeruvmsTypes(), true);
    (void)registered;
}" text "${text}")
file(WRITE "${FILE}" "${text}")
