# env: the MuJoCo tasks (Gymnasium v4 semantics); the MJCF files are compiled
# into the library.
set(VTE_ASSETS
  ${CMAKE_CURRENT_SOURCE_DIR}/assets/hopper.xml
  ${CMAKE_CURRENT_SOURCE_DIR}/assets/walker2d.xml
  ${CMAKE_CURRENT_SOURCE_DIR}/assets/half_cheetah.xml
  ${CMAKE_CURRENT_SOURCE_DIR}/assets/pusher.xml
  ${CMAKE_CURRENT_SOURCE_DIR}/assets/humanoidstandup.xml
)
set(VTE_ASSETS_CC ${CMAKE_CURRENT_BINARY_DIR}/embedded_assets.cc)
add_custom_command(
  OUTPUT ${VTE_ASSETS_CC}
  COMMAND ${CMAKE_COMMAND} "-DASSETS=${VTE_ASSETS}" -DOUTPUT=${VTE_ASSETS_CC}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  DEPENDS ${VTE_ASSETS} ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  COMMENT "Embedding MJCF models"
  VERBATIM)
vte_add_library(vte_env
  SOURCES mujoco_model.cc mujoco_env.cc reset_noise.cc locomotion_env.cc
          hopper.cc walker2d.cc half_cheetah.cc pusher.cc humanoid_standup.cc
          tasks.cc vector_env.cc perturbed_env.cc
          ${VTE_ASSETS_CC}
  DEPS vte_util mujoco::mujoco)
