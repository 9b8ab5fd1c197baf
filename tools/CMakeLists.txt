# One executable per folder: tools/<name>/*.cc -> <name>.
file(GLOB MG_TOOL_DIRS LIST_DIRECTORIES true CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${MG_TOOL_DIRS})
  if(IS_DIRECTORY ${dir})
    get_filename_component(name ${dir} NAME)
    file(GLOB srcs CONFIGURE_DEPENDS ${dir}/*.cc)
    add_executable(${name} ${srcs})
    target_link_libraries(${name} PRIVATE mg_io CLI11::CLI11)
    mg_compile_as_glue(${name})
  endif()
endforeach()
