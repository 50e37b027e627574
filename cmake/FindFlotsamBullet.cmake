# Wraps Debian's Bullet package once as the imported target Bullet::Bullet.
#
# Debian's BulletConfig.cmake reports include and library folders relative to
# the prefix ("include/bullet"), so they are joined to BULLET_ROOT_DIR here.
# FLOTSAM_DOUBLE selects the -float64 build of the libraries, whose config file
# also carries the BT_USE_DOUBLE_PRECISION definition that every user of the
# headers must see.
if(FLOTSAM_DOUBLE)
  # Both configs live in one folder (cmake/bullet); only the file differs.
  find_package(Bullet CONFIG QUIET CONFIGS BulletConfig-float64.cmake)
else()
  find_package(Bullet CONFIG QUIET CONFIGS BulletConfig.cmake)
endif()

include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(FlotsamBullet REQUIRED_VARS BULLET_FOUND BULLET_ROOT_DIR
                                  VERSION_VAR BULLET_VERSION_STRING)

if(FlotsamBullet_FOUND AND NOT TARGET Bullet::Bullet)
  set(_suffix "")
  if(FLOTSAM_DOUBLE)
    set(_suffix "-float64")
  endif()
  add_library(Bullet::Bullet INTERFACE IMPORTED)
  set(_libs "")
  foreach(_component BulletDynamics BulletCollision LinearMath)
    find_library(FLOTSAM_${_component}${_suffix}_LIBRARY NAMES ${_component}${_suffix}
                 HINTS "${BULLET_ROOT_DIR}/${BULLET_LIBRARY_DIRS}" REQUIRED)
    list(APPEND _libs "${FLOTSAM_${_component}${_suffix}_LIBRARY}")
  endforeach()
  target_include_directories(Bullet::Bullet INTERFACE "${BULLET_ROOT_DIR}/${BULLET_INCLUDE_DIR}")
  target_link_libraries(Bullet::Bullet INTERFACE ${_libs})
  if(FLOTSAM_DOUBLE)
    target_compile_definitions(Bullet::Bullet INTERFACE BT_USE_DOUBLE_PRECISION)
  endif()
endif()
