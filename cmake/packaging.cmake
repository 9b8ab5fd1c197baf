# Install layout and Debian packages. Component `client` (package
# mgserve-client): mgclient, the proto files and the descriptor set
# (proto/CMakeLists.txt installs it into the default component); component
# `server` (mgserve-server): mgserver and the offline tools. Every installed
# tool has a man page (help2man, from its --help and --version) and bash and
# zsh completions (cmake/completions.py, from its CLI11 --help), generated
# at build time.
include(GNUInstallDirs)
find_program(MG_HELP2MAN help2man REQUIRED)
# The system interpreter first: completions.py needs only its standard library.
find_program(MG_PYTHON3 python3 HINTS /usr/bin REQUIRED)

set(MG_GENERATED_DOCS ${CMAKE_BINARY_DIR}/share)
set(MG_BASH_COMPLETIONS ${CMAKE_INSTALL_DATADIR}/bash-completion/completions)
set(MG_ZSH_COMPLETIONS ${CMAKE_INSTALL_DATADIR}/zsh/site-functions)

# Installs tool `target` into `component` with its man page (`summary`: the
# page's one-line NAME) and completions; mg_docs builds the pages.
function(mg_install_tool target component summary)
  install(TARGETS ${target} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
          COMPONENT ${component})
  set(page ${MG_GENERATED_DOCS}/man/man1/${target}.1)
  set(bash ${MG_GENERATED_DOCS}/bash/${target})
  set(zsh ${MG_GENERATED_DOCS}/zsh/_${target})
  add_custom_command(
    OUTPUT ${page} ${bash} ${zsh}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${MG_GENERATED_DOCS}/man/man1
    COMMAND ${MG_HELP2MAN} --no-info --no-discard-stderr --name=${summary}
            --output=${page} $<TARGET_FILE:${target}>
    COMMAND ${MG_PYTHON3} ${CMAKE_SOURCE_DIR}/cmake/completions.py
            ${target} $<TARGET_FILE:${target}> ${bash} ${zsh}
    DEPENDS ${target} ${CMAKE_SOURCE_DIR}/cmake/completions.py
    COMMENT "man page and completions of ${target}"
    VERBATIM)
  add_custom_target(${target}_docs DEPENDS ${page} ${bash} ${zsh})
  if(NOT TARGET mg_docs)
    add_custom_target(mg_docs ALL)
  endif()
  add_dependencies(mg_docs ${target}_docs)
  install(FILES ${page} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1
          COMPONENT ${component})
  install(FILES ${bash} DESTINATION ${MG_BASH_COMPLETIONS}
          COMPONENT ${component})
  install(FILES ${zsh} DESTINATION ${MG_ZSH_COMPLETIONS}
          COMPONENT ${component})
endfunction()

mg_install_tool(mgclient client "submit captures to mgserver and follow jobs")
install(DIRECTORY ${CMAKE_SOURCE_DIR}/proto/
        DESTINATION ${CMAKE_INSTALL_DATADIR}/mgserve/proto
        COMPONENT client FILES_MATCHING PATTERN "*.proto")

if(NOT MG_CLIENT_ONLY)
  mg_install_tool(mgserver server "MaterialGAN SVBRDF reconstruction service")
  mg_install_tool(mgrecon server "reconstruct SVBRDF maps from a capture")
  mg_install_tool(mgrender server "render or relight SVBRDF maps")
  mg_install_tool(mgregister server "register photos of the AprilTag frame")
  mg_install_tool(mgmodel server "inspect and sample a MaterialGAN model")
  mg_install_tool(mgcost server "measure a configuration's peak memory")
  mg_install_tool(mgsample server "resample a capture's photos")
  mg_install_tool(mgbench server "benchmark error against time")
  mg_install_tool(mgloadtest server "concurrent submit and watch load")
endif()

# Debian packages: cpack -G DEB in the build folder. Library dependencies
# come from dpkg-shlibdeps (every shared library the binaries load).
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME mgserve)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "mgserve maintainers <mgserve@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "MaterialGAN SVBRDF reconstruction as a gRPC service")
set(CPACK_DEB_COMPONENT_INSTALL ON)
if(MG_CLIENT_ONLY)
  set(CPACK_COMPONENTS_ALL client)
else()
  set(CPACK_COMPONENTS_ALL client server)
endif()
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_CLIENT_PACKAGE_NAME mgserve-client)
set(CPACK_DEBIAN_SERVER_PACKAGE_NAME mgserve-server)
set(CPACK_DEBIAN_CLIENT_PACKAGE_SECTION net)
set(CPACK_DEBIAN_SERVER_PACKAGE_SECTION science)
set(CPACK_COMPONENT_CLIENT_DESCRIPTION
    "mgclient: submit captures to an mgserver and fetch the SVBRDF maps")
set(CPACK_COMPONENT_SERVER_DESCRIPTION
    "mgserver and the offline reconstruction, rendering and benchmark tools")
# The server image's health check and docs use mgclient beside mgserver.
set(CPACK_DEBIAN_SERVER_PACKAGE_DEPENDS
    "mgserve-client (= ${PROJECT_VERSION})")
include(CPack)
# tests/packaging installs this tree (the tools and their docs, the
# descriptor set) and reads the generated completions.
if(TARGET test_packaging)
  add_dependencies(test_packaging mg_docs mg_descriptor_set)
endif()
