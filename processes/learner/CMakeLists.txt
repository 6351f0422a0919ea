# cocarry-learner: thin main over the learner core (log loader, live collector, training run, model publisher).
add_library(cocarry_learner_core STATIC log_loader.cpp learner.cpp)
target_link_libraries(cocarry_learner_core PUBLIC cocarry_include)
target_link_libraries(cocarry_learner_core PUBLIC cocarry_lfd cocarry_bus PRIVATE cocarry_warnings)

add_executable(cocarry-learner main.cpp)
target_link_libraries(cocarry-learner PRIVATE cocarry_learner_core cocarry_warnings)
set_target_properties(cocarry-learner PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
