project_name_override: uav-planner-client
package_name_override: uav_planner_client
# SVG maps are text the client hands on as bytes.
content_type_overrides:
  image/svg+xml: application/octet-stream
