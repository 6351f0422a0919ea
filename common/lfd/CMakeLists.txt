# cocarry_lfd: learning from demonstration of the co-carrying task — demonstrations assembled from time-stamped
# records, automatic (or manual) lift / carry / lower segmentation, per-stage GMM + stiffness training, training
# report. Pure C++ + Eigen + nlohmann_json on top of cocarry_learning and cocarry_model (no LCM).
add_library(cocarry_lfd STATIC
  demonstration.cpp
  segmentation.cpp
  training.cpp
  report.cpp
  anomaly_calibration.cpp
  tp_training.cpp)
target_link_libraries(cocarry_lfd PUBLIC cocarry_include)
target_link_libraries(cocarry_lfd
  PUBLIC cocarry_learning cocarry_model cocarry_util Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE cocarry_warnings)
target_compile_options(cocarry_lfd PRIVATE $<$<CONFIG:Release>:-O2>)
set_target_properties(cocarry_lfd PROPERTIES POSITION_INDEPENDENT_CODE ON)
