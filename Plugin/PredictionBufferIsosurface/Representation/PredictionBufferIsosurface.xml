<ServerManagerConfiguration>
  <ProxyGroup name="representations">
    <!-- The "Volume" representation of image data with the prediction-buffer mapper.
         It inherits every property of UniformGridVolumeRepresentation; only those
         exposed below appear in the panel. -->
    <RepresentationProxy name="PredictionBufferIsosurfaceRepresentation"
                         class="vtkPredictionBufferIsosurfaceRepresentation"
                         processes="client|renderserver|dataserver"
                         si_class="vtkSIProxy"
                         base_proxygroup="representations"
                         base_proxyname="UniformGridVolumeRepresentation">
      <Documentation>
        Ray-cast isosurface of image data. While the view rotates each pixel starts its
        search where the previous frame found the surface (the prediction buffer);
        still renders are fully traversed.
      </Documentation>

      <!-- An isosurface without shading is a flat silhouette: shade by default
           (override="1" replaces the inherited property of the same name). -->
      <IntVectorProperty name="Shade"
                         override="1"
                         command="SetShade"
                         default_values="1"
                         number_of_elements="1">
        <BooleanDomain name="bool" />
        <Documentation>Phong shading with the view's lights.</Documentation>
      </IntVectorProperty>

      <DoubleVectorProperty name="Isovalue"
                            label="Isovalue"
                            command="SetIsovalue"
                            number_of_elements="1"
                            default_values="0"
                            animateable="1">
        <ArrayRangeDomain name="scalar_range" default_mode="mid">
          <RequiredProperties>
            <Property function="Input" name="Input" />
            <Property function="ArraySelection" name="ColorArrayName" />
          </RequiredProperties>
        </ArrayRangeDomain>
        <Documentation>
          The scalar value of the surface, in the range of the array chosen under
          Coloring. Changing it discards the prediction: the next frame is fully
          traversed.
        </Documentation>
      </DoubleVectorProperty>

      <DoubleVectorProperty name="SurfaceColor"
                            panel_widget="color_selector"
                            label="Surface Color"
                            command="SetSurfaceColor"
                            number_of_elements="3"
                            default_values="0.9 0.9 0.9">
        <DoubleRangeDomain name="range" min="0 0 0" max="1 1 1" />
        <Documentation>
          Colour of the surface (when Map Isovalue Color is off). No effect on speed.
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator"
                                   mode="visibility"
                                   property="MapIsovalueColor"
                                   value="0" />
        </Hints>
      </DoubleVectorProperty>

      <IntVectorProperty name="MapIsovalueColor"
                         label="Map Isovalue Color"
                         command="SetMapIsovalueColor"
                         number_of_elements="1"
                         default_values="0">
        <BooleanDomain name="bool" />
        <Documentation>
          Colour the surface with the colour map's colour at the isovalue instead of
          Surface Color. No effect on speed.
        </Documentation>
      </IntVectorProperty>

      <IntVectorProperty name="PredictionEnabled"
                         label="Prediction"
                         command="SetPredictionEnabled"
                         number_of_elements="1"
                         default_values="1">
        <BooleanDomain name="bool" />
        <Documentation>
          On: interactive renders start each ray where the previous frame hit the
          surface (faster rotation; a surface that moves in front of the predicted one
          can be missed until the next full frame). Off: every frame by full traversal
          (slowest, exact with respect to the traversal).
        </Documentation>
      </IntVectorProperty>

      <IntVectorProperty name="FullRefreshInterval"
                         label="Full Refresh Interval (alpha)"
                         command="SetFullRefreshInterval"
                         number_of_elements="1"
                         default_values="20">
        <IntRangeDomain name="range" min="1" max="100" />
        <Documentation>
          alpha: one interactive frame in this many is fully traversed, repairing
          surfaces the prediction cannot see. Smaller: fewer errors, slower on average;
          1 means every frame is full.
        </Documentation>
      </IntVectorProperty>

      <IntVectorProperty name="RefreshMode"
                         label="Refresh Mode"
                         command="SetRefreshMode"
                         number_of_elements="1"
                         default_values="1">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Periodic" />
          <Entry value="1" text="Rolling" />
        </EnumerationDomain>
        <Documentation>
          How the full-traversal verification is spread. Rolling (default): every
          interactive frame fully traverses 1/alpha of the pixels, so no frame is a
          spike. Periodic: the paper's whole frame every alpha frames.
        </Documentation>
      </IntVectorProperty>

      <IntVectorProperty name="CertifyLocal"
                         label="Certify Local Traversal"
                         command="SetCertifyLocal"
                         number_of_elements="1"
                         default_values="1">
        <BooleanDomain name="bool" />
        <Documentation>
          On (default): after a predicted hit, the ray in front of it is searched too
          (sparsely, skipping empty bricks), so a surface that moved in front is shown at
          once. Off: faster, such surfaces wait for the refresh.
        </Documentation>
      </IntVectorProperty>

      <IntVectorProperty name="RetraverseLostHits"
                         label="Retraverse Lost Hits"
                         command="SetRetraverseLostHits"
                         number_of_elements="1"
                         default_values="1">
        <BooleanDomain name="bool" />
        <Documentation>
          On (default): a pixel whose predicted surface is no longer found near its last
          depth is fully traversed at once, so parts thinner than a step stay on screen
          while the view turns. Off: a few per cent faster, such parts flicker.
        </Documentation>
      </IntVectorProperty>

      <IntVectorProperty name="SearchNeighbourDepths"
                         label="Search Neighbour Depths"
                         command="SetSearchNeighbourDepths"
                         number_of_elements="1"
                         default_values="1">
        <BooleanDomain name="bool" />
        <Documentation>
          On (default): where a neighbouring pixel found the surface nearer than this
          pixel's last depth, the ray around that depth is searched cell by cell, so a
          thin part found at one pixel spreads to the next. Off: a little faster, such
          parts appear only where the refresh reaches.
        </Documentation>
      </IntVectorProperty>

      <IntVectorProperty name="KeepMisses"
                         label="Keep Misses"
                         command="SetKeepMisses"
                         number_of_elements="1"
                         default_values="1">
        <BooleanDomain name="bool" />
        <Documentation>
          On (default): a pixel that missed the surface, with no hit nearby within the
          frame's screen motion, misses again without a search (verified by the refresh).
          Off: every such pixel is searched again.
        </Documentation>
      </IntVectorProperty>

      <IntVectorProperty name="Predictor"
                         label="Predictor"
                         command="SetPredictor"
                         number_of_elements="1"
                         default_values="2">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Same Pixel" />
          <Entry value="1" text="Reprojection" />
          <Entry value="2" text="Adaptive" />
        </EnumerationDomain>
        <Documentation>
          Where a pixel's search starts. Same Pixel: its own last hit. Reprojection: the
          last frame's hits moved to where they now project; far fewer mismatched pixels
          when the view turns a few degrees a frame, a few per cent slower when it turns
          less. Adaptive (default): Reprojection on the frames on which the volume moved
          by more than one and a half steps in depth, Same Pixel on the others.
        </Documentation>
      </IntVectorProperty>

      <DoubleVectorProperty name="SilhouetteThreshold"
                            label="Silhouette Threshold"
                            command="SetSilhouetteThreshold"
                            number_of_elements="1"
                            default_values="0">
        <DoubleRangeDomain name="range" min="0" max="100" />
        <Documentation>
          Voxels; 0 (default) is off. A predicted pixel next to a neighbour nearer by
          more than this is fully traversed: more accurate at depth edges, slower.
        </Documentation>
      </DoubleVectorProperty>

      <DoubleVectorProperty name="KappaMin"
                            label="Kappa Min"
                            command="SetKappaMin"
                            number_of_elements="1"
                            default_values="0.3">
        <DoubleRangeDomain name="range" min="0.01" max="2" />
        <Documentation>
          Smallest kappa, for the smoothest bricks: the step of sparse and local
          traversal is 1/kappa voxels. Larger: smaller steps, fewer missed thin
          surfaces, slower.
        </Documentation>
      </DoubleVectorProperty>

      <DoubleVectorProperty name="KappaMax"
                            label="Kappa Max"
                            command="SetKappaMax"
                            number_of_elements="1"
                            default_values="0.4">
        <DoubleRangeDomain name="range" min="0.01" max="2" />
        <Documentation>
          Largest kappa, for the bricks of highest variance (step 1/kappa voxels).
          Larger: finer steps where the field varies most, fewer misses, slower.
        </Documentation>
      </DoubleVectorProperty>

      <IntVectorProperty name="BrickSize"
                         label="Brick Size"
                         command="SetBrickSize"
                         number_of_elements="1"
                         default_values="8">
        <IntRangeDomain name="range" min="2" max="64" />
        <Documentation>
          Cells per brick edge for the min/max/variance statistics. Smaller: empty
          space is skipped more tightly and kappa follows the field more closely, but
          the statistics take more memory and time to build when the data changes.
        </Documentation>
      </IntVectorProperty>

      <IntVectorProperty name="RefinementIterations"
                         label="Refinement Iterations"
                         command="SetRefinementIterations"
                         number_of_elements="1"
                         default_values="3">
        <IntRangeDomain name="range" min="0" max="20" />
        <Documentation>
          Bisection steps after sparse or local traversal brackets the surface with a
          full step; each halves the depth error bound at the cost of one sample per
          pixel. A bracket cut short by a brick's face is bisected only to the same width.
        </Documentation>
      </IntVectorProperty>

      <IntVectorProperty name="NormalOrder"
                         label="Normal Order"
                         command="SetNormalOrder"
                         number_of_elements="1"
                         default_values="2">
        <EnumerationDomain name="enum">
          <Entry text="2nd order (6 samples)" value="2" />
          <Entry text="4th order (12 samples)" value="4" />
        </EnumerationDomain>
        <Documentation>
          Central differences for the shading normal: 2nd order (6 samples per hit,
          faster) or 4th order (12 samples, smoother shading on curved surfaces).
        </Documentation>
      </IntVectorProperty>

      <IntVectorProperty name="IntersectionMode"
                         label="Intersection Mode"
                         command="SetIntersectionMode"
                         number_of_elements="1"
                         default_values="1">
        <EnumerationDomain name="enum">
          <Entry text="Linear" value="0" />
          <Entry text="Exact" value="1" />
        </EnumerationDomain>
        <Documentation>
          How full traversal finds the hit inside a cell: Exact (the default) solves the
          trilinear field along the ray as a cubic and finds its first crossing; Linear
          interpolates between the cell's entry and exit (the paper's, a few per cent
          faster, and blind to a crossing that enters and leaves one cell).
        </Documentation>
      </IntVectorProperty>

      <IntVectorProperty name="Backend"
                         label="Backend"
                         command="SetBackend"
                         number_of_elements="1"
                         default_values="0">
        <EnumerationDomain name="enum">
          <Entry text="Auto" value="0" />
          <Entry text="CPU" value="1" />
          <Entry text="CUDA" value="2" />
        </EnumerationDomain>
        <Documentation>
          Where the rays are cast: Auto takes CUDA when the build has it and a GPU is
          present, else the CPU (all cores). CUDA without a GPU falls back to the CPU
          with an error message.
        </Documentation>
      </IntVectorProperty>
      <!-- End of PredictionBufferIsosurfaceRepresentation -->
    </RepresentationProxy>

    <Extension name="UniformGridRepresentation">
      <RepresentationType subproxy="PredictionBufferIsosurfaceRepresentation"
                          text="Prediction Buffer Isosurface" />
      <SubProxy>
        <Proxy name="PredictionBufferIsosurfaceRepresentation"
               proxygroup="representations"
               proxyname="PredictionBufferIsosurfaceRepresentation" />
        <ShareProperties subproxy="SurfaceRepresentation">
          <Exception name="Input" />
          <Exception name="Visibility" />
        </ShareProperties>
        <ExposedProperties>
          <PropertyGroup label="Prediction Buffer Isosurface">
            <Property name="Isovalue" />
            <Property name="SurfaceColor" />
            <Property name="MapIsovalueColor" />
            <Property name="PredictionEnabled" />
            <Property name="FullRefreshInterval" />
            <Property name="RefreshMode" />
            <Property name="CertifyLocal" />
            <Property name="RetraverseLostHits" />
            <Property name="SearchNeighbourDepths" />
            <Property name="KeepMisses" />
            <Property name="Predictor" />
            <Property name="SilhouetteThreshold" />
            <Property name="KappaMin" />
            <Property name="KappaMax" />
            <Property name="BrickSize" />
            <Property name="RefinementIterations" />
            <Property name="NormalOrder" />
            <Property name="IntersectionMode" />
            <Property name="Backend" />
            <Hints>
              <PropertyWidgetDecorator type="GenericDecorator"
                                       mode="visibility"
                                       property="Representation"
                                       value="Prediction Buffer Isosurface" />
            </Hints>
          </PropertyGroup>
        </ExposedProperties>
      </SubProxy>
    </Extension>
  </ProxyGroup>
</ServerManagerConfiguration>
