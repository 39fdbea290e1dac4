name: morphomesh
display_name: morphomesh
visibility: public
categories: ["Segmentation", "Utilities"]
contributions:
  commands:
    - id: morphomesh.mesh_widget
      python_name: morphomesh._napari._widgets:MeshWidget
      title: Mesh segmentation (whole pipeline)
    - id: morphomesh.contour_widget
      python_name: morphomesh._napari._widgets:contour_widget
      title: "Stage 1: contour (inner gradient)"
    - id: morphomesh.thin_zones_widget
      python_name: morphomesh._napari._widgets:thin_zones_widget
      title: "Stage 2: thin zones"
    - id: morphomesh.skeletons_widget
      python_name: morphomesh._napari._widgets:skeletons_widget
      title: "Stage 3: skeletons"
    - id: morphomesh.remarkable_points_widget
      python_name: morphomesh._napari._widgets:remarkable_points_widget
      title: "Stage 3: remarkable points (segmentation -> Points)"
    - id: morphomesh.pslg_widget
      python_name: morphomesh._napari._widgets:pslg_widget
      title: "Stage 4-5: PSLG (segmentation + remarkable points -> Shapes)"
    - id: morphomesh.interior_points_widget
      python_name: morphomesh._napari._widgets:interior_points_widget
      title: "Stage 6: interior points (segmentation + PSLG -> Points)"
    - id: morphomesh.triangulation_widget
      python_name: morphomesh._napari._widgets:triangulation_widget
      title: "Stage 7: triangulation (PSLG + interior points -> mesh)"
    - id: morphomesh.surface_widget
      python_name: morphomesh._napari._widgets:surface_widget
      title: "Volume stage 4-5: surface (3D segmentation -> Surface)"
    - id: morphomesh.volume_points_widget
      python_name: morphomesh._napari._widgets:volume_points_widget
      title: "Volume stage 6: interior points (3D segmentation -> Points)"
    - id: morphomesh.tetrahedra_widget
      python_name: morphomesh._napari._widgets:tetrahedra_widget
      title: "Volume stage 7: tetrahedra (surface + interior points -> mesh)"
    - id: morphomesh.effective_properties_widget
      python_name: morphomesh._napari._widgets:EffectivePropertiesWidget
      title: "Effective properties (mesh layer -> tensor, fluctuation field)"
    - id: morphomesh.sample_article
      python_name: morphomesh._napari._sample_data:article_sample
      title: Article-like shape (binary)
    - id: morphomesh.sample_micrograph
      python_name: morphomesh._napari._sample_data:micrograph_sample
      title: Micrograph-like segmentation (binary)
    - id: morphomesh.sample_nuclei
      python_name: morphomesh._napari._sample_data:nuclei_sample
      title: Touching nuclei (labels)
    - id: morphomesh.sample_grains
      python_name: morphomesh._napari._sample_data:grains_sample
      title: Grain map (labels)
    - id: morphomesh.sample_phases
      python_name: morphomesh._napari._sample_data:phases_sample
      title: Three-phase material (labels)
    - id: morphomesh.sample_coins
      python_name: morphomesh._napari._sample_data:coins_sample
      title: Coins (scikit-image) and their segmentation
    - id: morphomesh.get_reader
      python_name: morphomesh._napari._io:get_reader
      title: Open a mesh file (Gmsh, VTK, XDMF, Abaqus, Medit)
    - id: morphomesh.get_stack_reader
      python_name: morphomesh._napari._io:get_stack_reader
      title: Open a TIFF stack with its voxel size (OME or ImageJ metadata) as the scale
    - id: morphomesh.write_mesh
      python_name: morphomesh._napari._io:write_mesh_layer
      title: Save a mesh layer (Gmsh, VTK, XDMF, Abaqus, Medit)
  readers:
    - command: morphomesh.get_reader
      filename_patterns: ["*.msh", "*.vtu", "*.xdmf", "*.inp", "*.mesh"]
      accepts_directories: false
    - command: morphomesh.get_stack_reader
      filename_patterns: ["*.tif", "*.tiff"]
      accepts_directories: false
  writers:
    - command: morphomesh.write_mesh
      layer_types: ["surface"]
      filename_extensions: [".msh", ".vtu", ".xdmf", ".inp", ".mesh"]
      display_name: morphomesh mesh
  widgets:
    - command: morphomesh.mesh_widget
      display_name: Mesh segmentation
    - command: morphomesh.effective_properties_widget
      display_name: Effective properties
    - command: morphomesh.contour_widget
      display_name: Contour
    - command: morphomesh.thin_zones_widget
      display_name: Thin zones
    - command: morphomesh.skeletons_widget
      display_name: Skeletons
    - command: morphomesh.remarkable_points_widget
      display_name: Remarkable points
    - command: morphomesh.pslg_widget
      display_name: PSLG
    - command: morphomesh.interior_points_widget
      display_name: Interior points
    - command: morphomesh.triangulation_widget
      display_name: Triangulation
    - command: morphomesh.surface_widget
      display_name: Surface (volume)
    - command: morphomesh.volume_points_widget
      display_name: Interior points (volume)
    - command: morphomesh.tetrahedra_widget
      display_name: Tetrahedra (volume)
  menus:
    napari/layers/segment:
      - submenu: morphomesh_stages
      - command: morphomesh.mesh_widget
    morphomesh_stages:
      - command: morphomesh.contour_widget
      - command: morphomesh.thin_zones_widget
      - command: morphomesh.skeletons_widget
      - command: morphomesh.remarkable_points_widget
      - command: morphomesh.pslg_widget
      - command: morphomesh.interior_points_widget
      - command: morphomesh.triangulation_widget
      - command: morphomesh.surface_widget
      - command: morphomesh.volume_points_widget
      - command: morphomesh.tetrahedra_widget
  submenus:
    - id: morphomesh_stages
      label: Mesh by stages (morphomesh)
  sample_data:
    - command: morphomesh.sample_article
      key: article
      display_name: Article-like shape (morphomesh)
    - command: morphomesh.sample_micrograph
      key: micrograph
      display_name: Micrograph-like segmentation (morphomesh)
    - command: morphomesh.sample_nuclei
      key: nuclei
      display_name: Touching nuclei, labels (morphomesh)
    - command: morphomesh.sample_grains
      key: grains
      display_name: Grain map, labels (morphomesh)
    - command: morphomesh.sample_phases
      key: phases
      display_name: Three-phase material, labels (morphomesh)
    - command: morphomesh.sample_coins
      key: coins
      display_name: Coins and segmentation (morphomesh)
