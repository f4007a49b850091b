# The Python package `chute`, assembled in build/python/chute: the sources of
# python/chute and the protobuf/gRPC stubs that Debian's protoc and
# grpc_python_plugin generate from proto/ (into chute/v1, where the stubs'
# own `from chute.v1 import ...` finds them).
#
# CHUTE_PYTHON_USER_SITE (ON): the build writes chute-build.pth into the
# interpreter's user site-packages (`python3 -m site --user-site`), naming
# build/python, so that `import chute` works after the README's set-up
# command with nothing installed. `make install` puts the package into
# CHUTE_PYTHON_INSTALL_DIR instead (Debian's dist-packages of the prefix).

# Debian's interpreter, which has the Debian modules (python3-h5py, ...),
# rather than whatever python3 comes first on PATH (a pyenv's, say).
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter)
find_program(GRPC_PYTHON_PLUGIN grpc_python_plugin REQUIRED)

option(CHUTE_PYTHON_USER_SITE "Put build/python on the Python path of the user who builds (a .pth file in the user site-packages)" ON)
set(CHUTE_PYTHON_INSTALL_DIR "" CACHE STRING
    "Where `install` puts the Python package chute, relative to the install prefix (empty: Debian's dist-packages of the prefix)")

set(CHUTE_PYTHON_DIR ${CMAKE_CURRENT_BINARY_DIR} PARENT_SCOPE)
set(CHUTE_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} PARENT_SCOPE)
set(out ${CMAKE_CURRENT_BINARY_DIR}/chute)

file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/chute/*.py)
set(copied)
foreach(src ${sources})
  get_filename_component(name ${src} NAME)
  add_custom_command(OUTPUT ${out}/${name}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${src} ${out}/${name}
    DEPENDS ${src} VERBATIM)
  list(APPEND copied ${out}/${name})
endforeach()

set(proto_dir ${PROJECT_SOURCE_DIR}/proto)
set(stubs ${out}/v1/__init__.py ${out}/v1/job_spec_pb2.py ${out}/v1/job_spec_pb2_grpc.py ${out}/v1/chute_service_pb2.py
          ${out}/v1/chute_service_pb2_grpc.py)
add_custom_command(OUTPUT ${stubs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}
  COMMAND protobuf::protoc -I ${proto_dir}
          --python_out=${CMAKE_CURRENT_BINARY_DIR} --grpc_python_out=${CMAKE_CURRENT_BINARY_DIR}
          --plugin=protoc-gen-grpc_python=${GRPC_PYTHON_PLUGIN}
          chute/v1/job_spec.proto chute/v1/chute_service.proto
  COMMAND ${CMAKE_COMMAND} -E touch ${out}/v1/__init__.py
  DEPENDS ${proto_dir}/chute/v1/job_spec.proto ${proto_dir}/chute/v1/chute_service.proto
  COMMENT "Generating the Python stubs of chute/v1" VERBATIM)

set(outputs ${copied} ${stubs})
if(CHUTE_PYTHON_USER_SITE)
  set(pth_stamp ${CMAKE_CURRENT_BINARY_DIR}/user-site-pth.stamp)
  add_custom_command(OUTPUT ${pth_stamp}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/write_pth.py ${CMAKE_CURRENT_BINARY_DIR} ${pth_stamp}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/write_pth.py VERBATIM)
  list(APPEND outputs ${pth_stamp})
endif()
add_custom_target(chute_python ALL DEPENDS ${outputs})

# Where the package goes is decided when installing, not when configuring:
# the .deb (CPack) installs under /usr whatever prefix the build was
# configured with. Debian's interpreter looks in /usr/lib/python3/dist-packages
# (prefix /usr) and /usr/local/lib/python3.X/dist-packages (other prefixes).
install(CODE "
  if(NOT \"${CHUTE_PYTHON_INSTALL_DIR}\" STREQUAL \"\")
    set(chute_python_dir \"${CHUTE_PYTHON_INSTALL_DIR}\")
  elseif(CMAKE_INSTALL_PREFIX STREQUAL \"/usr\")
    set(chute_python_dir lib/python3/dist-packages)
  else()
    set(chute_python_dir lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages)
  endif()
  file(INSTALL DESTINATION \"\${CMAKE_INSTALL_PREFIX}/\${chute_python_dir}\" TYPE DIRECTORY FILES \"${out}\"
       FILES_MATCHING PATTERN \"*.py\" PATTERN \"__pycache__\" EXCLUDE)
")
# Its tests are registered in tests/CMakeLists.txt (label python).
